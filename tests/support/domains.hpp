// Test support: DDS domain ids handed out at run time instead of picked by hand.
//
//   const test::DomainLease domain = test::lease_domain();
//   auto part = bus::make_participant({vendor, domain.id(), "test"}, qos);
//
// A lease is an exclusive flock(2) on /tmp/marc-test-domains/<id> (not the per-test TMPDIR:
// every test process of the host must see the same files), held until the lease is destroyed
// or the process dies, so ctest -j N never gives one id to two test processes at once. A lock
// of a killed process goes with it; nothing to clean up. The pool (10..41, 43..59) is kept
// clear of the ids older tests still pick by hand (42, 60..233).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace marc::test {

class DomainLease {
 public:
  DomainLease(int id, int fd) : id_(id), fd_(fd) {}
  DomainLease(DomainLease&& o) noexcept : id_(o.id_), fd_(std::exchange(o.fd_, -1)) {}
  DomainLease& operator=(DomainLease&&) = delete;
  DomainLease(const DomainLease&) = delete;
  ~DomainLease() {
    if (fd_ >= 0) ::close(fd_);  // releases the flock
  }
  int id() const { return id_; }

 private:
  int id_;
  int fd_;
};

inline constexpr std::array<std::pair<int, int>, 2> kDomainPool{{{10, 41}, {43, 59}}};

// The first free id of the pool, starting after the last one this process leased (a test
// that leases twice gets two ids). Throws when every id is held: too many parallel tests.
inline DomainLease lease_domain() {
  static int last = -1;
  const std::string dir = "/tmp/marc-test-domains";
  ::mkdir(dir.c_str(), 01777);  // EEXIST is fine
  ::chmod(dir.c_str(), 01777);  // another user's tests may lease too (sticky, like /tmp)
  int ids[64];
  int n = 0;
  for (const auto& [lo, hi] : kDomainPool) {
    for (int id = lo; id <= hi && n < 64; ++id) ids[n++] = id;
  }
  int start = 0;
  for (int i = 0; i < n; ++i) {
    if (ids[i] == last) start = i + 1;
  }
  for (int k = 0; k < n; ++k) {
    const int id = ids[(start + k) % n];
    const std::string path = dir + "/" + std::to_string(id);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      last = id;
      return DomainLease(id, fd);
    }
    ::close(fd);
  }
  throw std::runtime_error(
      "lease_domain: every domain id of the test pool (10..41, 43..59) is "
      "held by another test process; run fewer tests in parallel");
}

}  // namespace marc::test

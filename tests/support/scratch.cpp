// Every test process works in a scratch directory of its own, $TMPDIR/marc_test_<pid>. It is
// made before main() and exported as TMPDIR, so std::filesystem::temp_directory_path() in the
// test, and in every process the test starts (`marc launch`'s default log dir, the agents'
// files), lands in it. At exit it is removed when no test failed; when one failed, or the
// process died, or MARC_KEEP_TEST_FILES is set, it is kept and its path is printed, for a look
// at the logs. Linked into every
// GoogleTest binary by marc_add_gtest (cmake/MarcTesting.cmake).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace {

class ScratchRoot {
 public:
  ScratchRoot() {
    // Made first, so the UnitTest singleton outlives this object and the destructor may ask it.
    (void)::testing::UnitTest::GetInstance();
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) return;  // no usable TMPDIR: the tests then fail on their own paths, with names
    root_ = base / ("marc_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root_, ec);  // a directory of an earlier process with this pid
    if (!std::filesystem::create_directories(root_, ec) || ::setenv("TMPDIR", root_.c_str(), 1) != 0) {
      std::fprintf(stderr, "[scratch] cannot make %s (%s): tests write to %s\n", root_.c_str(), ec.message().c_str(),
                   base.c_str());
      root_.clear();
    }
  }
  ScratchRoot(const ScratchRoot&) = delete;
  ScratchRoot& operator=(const ScratchRoot&) = delete;
  ~ScratchRoot() {
    if (root_.empty()) return;
    if (::testing::UnitTest::GetInstance()->Failed()) {
      std::fprintf(stderr, "[scratch] a test failed: its files are kept in %s\n", root_.c_str());
      return;
    }
    if (const char* keep = std::getenv("MARC_KEEP_TEST_FILES"); keep != nullptr && *keep != '\0') {
      std::fprintf(stderr, "[scratch] MARC_KEEP_TEST_FILES is set: the files are kept in %s\n", root_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
  }

 private:
  std::filesystem::path root_;
};

const ScratchRoot g_scratch;

}  // namespace

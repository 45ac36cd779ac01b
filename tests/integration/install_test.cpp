// Installed, not built (issue 21): `cmake --install` into a scratch prefix gives binaries that
// find their QoS file and shipped systems under <prefix>/share/marc (not the source tree they
// were built from) and start the processes from <prefix>/bin; a lockstep mission runs from
// there. `cpack -G DEB` gives a package whose Depends are the Debian runtime libraries, and
// whose extracted tree runs too.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <string>

#include "support/domains.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  fs::path d = fs::temp_directory_path() / ("marc_install_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
std::string slurp(const fs::path& p) { return marc::test::slurp(p.string()); }
int run(const std::vector<std::string>& argv, const fs::path& out, std::chrono::seconds limit = 120s) {
  marc::test::Child c(argv, out.string(), out.string() + ".err");
  return c.wait(limit);
}
std::string both(const fs::path& out) { return slurp(out) + slurp(out.string() + ".err"); }

TEST(Install, APrefixRunsALockstepMissionOnItsOwnDataAndBinaries) {
  const fs::path d = scratch();
  const fs::path prefix = d / "usr";
  ASSERT_EQ(run({MARC_CMAKE, "--install", MARC_BUILD_DIR, "--prefix", prefix.string(), "--strip"}, d / "install.out"),
            0)
      << both(d / "install.out");
  for (const char* f : {"bin/marc", "bin/marc-plant", "bin/marc-planner", "bin/marc-monitor", "bin/marc-control",
                        "share/marc/qos/marc.qos.yaml", "share/marc/systems/agents-realtime.yaml",
                        "share/marc/idl/mission.idl", "share/doc/marc/README.md"}) {
    EXPECT_TRUE(fs::exists(prefix / f)) << f;
  }
  const std::string marc = (prefix / "bin/marc").string();
  ASSERT_EQ(run({marc, "--version"}, d / "version.out"), 0) << both(d / "version.out");
  EXPECT_NE(slurp(d / "version.out").find("marc 0.1.0"), std::string::npos) << slurp(d / "version.out");

  // The QoS file and the processes: the installed ones.
  const auto domain = marc::test::lease_domain();
  const std::string dom = std::to_string(domain.id());
  (void)run({marc, "topic", "info", "marc/sim/tick", "--domain", dom, "--wait", "0.2"}, d / "info.out");
  EXPECT_NE(slurp(d / "info.out").find("QoS file " + (prefix / "share/marc/qos/marc.qos.yaml").string()),
            std::string::npos)
      << both(d / "info.out");
  ASSERT_EQ(run({marc, "launch", "fbl-lockstep", "--dry-run"}, d / "dry.out"), 0) << both(d / "dry.out");
  EXPECT_NE(slurp(d / "dry.out").find((prefix / "bin/marc-plant").string() + " --name plant"), std::string::npos)
      << slurp(d / "dry.out");

  // A mission from the installed tree, its system file from share/marc/systems.
  ASSERT_EQ(run({marc, "launch", "fbl-lockstep", "--domain", dom, "--log-dir", (d / "logs").string()}, d / "launch.out",
                180s),
            0)
      << both(d / "launch.out");
  const std::string l = slurp(d / "launch.out");
  EXPECT_NE(l.find("system fbl-lockstep (" + (prefix / "share/marc/systems/fbl-lockstep.yaml").string() + ")"),
            std::string::npos)
      << l;
  EXPECT_NE(l.find("plant (plant, cyclonedds, host local) started"), std::string::npos) << l;
  fs::remove_all(d);
}

// The installed tree alone: the source tree and the build tree (inside it) hidden under an empty
// tmpfs in a mount namespace of the mission's own (unshare -m), so a fallback to the paths the
// binaries were built from has nothing to find. Skipped where mount namespaces are not allowed.
TEST(Install, AnInstalledTreeRunsAMissionWithTheSourceTreeHidden) {
  const fs::path d = scratch() / "hidden";
  fs::create_directories(d);
  const fs::path prefix = d / "usr";
  ASSERT_EQ(run({MARC_CMAKE, "--install", MARC_BUILD_DIR, "--prefix", prefix.string(), "--strip"}, d / "install.out"),
            0)
      << both(d / "install.out");
  const std::string src = MARC_SOURCE_DIR;
  ASSERT_FALSE(prefix.string().rfind(src, 0) == 0) << "the prefix must lie outside the source tree";
  if (run({"/usr/bin/unshare", "-m", "--propagation", "private", "/bin/sh", "-c",
           "mount -t tmpfs marc-probe '" + src + "'"},
          d / "probe.out") != 0) {
    GTEST_SKIP() << "no mount namespace or tmpfs mount here: " << both(d / "probe.out");
  }
  const auto domain = marc::test::lease_domain();
  // The shell fails (exit 97) unless the source tree is really gone in the namespace; the mission
  // runs from / (a working directory inside the hidden tree would still see it).
  const std::string script = "mount -t tmpfs marc-hidden '" + src + "' && ! test -e '" + src +
                             "/CMakeLists.txt' || exit 97; cd / && exec '" + (prefix / "bin/marc").string() +
                             "' launch fbl-lockstep --domain " + std::to_string(domain.id()) + " --log-dir '" +
                             (d / "logs").string() + "'";
  const int rc =
      run({"/usr/bin/unshare", "-m", "--propagation", "private", "/bin/sh", "-c", script}, d / "launch.out", 180s);
  ASSERT_NE(rc, 97) << "the source tree was still visible: " << both(d / "launch.out");
  ASSERT_EQ(rc, 0) << both(d / "launch.out");
  const std::string l = slurp(d / "launch.out");
  EXPECT_NE(l.find("system fbl-lockstep (" + (prefix / "share/marc/systems/fbl-lockstep.yaml").string() + ")"),
            std::string::npos)
      << l;
  EXPECT_NE(l.find("reached"), std::string::npos) << l;
  // The processes found the installed QoS file too: with no QoS file they exit 2 and the
  // launch with them. Outside the namespace the source tree is all there.
  EXPECT_TRUE(fs::exists(src + "/CMakeLists.txt"));
  fs::remove_all(d);
}

// An agent of your own (issue 21 item 1): the example installed with marc's docs
// (share/doc/marc/examples/odometer) is configured with find_package(marc) against the prefix,
// built, installed into it, and run beside a lockstep mission of the installed tree: it gets its
// estimates over the bus. Where mount namespaces are allowed, all of it with the source tree
// hidden (so nothing of the build can come from there).
TEST(Install, AnAgentOfYourOwnBuildsAgainstTheInstalledPackageAndReadsAMission) {
  const fs::path d = scratch() / "agent";
  fs::create_directories(d);
  const fs::path prefix = d / "usr";
  ASSERT_EQ(run({MARC_CMAKE, "--install", MARC_BUILD_DIR, "--prefix", prefix.string(), "--strip"}, d / "install.out"),
            0)
      << both(d / "install.out");
  for (const char* f :
       {"lib/cmake/marc/marcConfig.cmake", "lib/cmake/marc/marcTargets.cmake", "lib/libmarc_bus.a",
        "include/marc/bus/bus.hpp", "include/marc/types/reflect_gen.hpp", "include/marc/generated/fastdds/mission.h",
        "share/doc/marc/examples/odometer/CMakeLists.txt"}) {
    EXPECT_TRUE(fs::exists(prefix / f)) << f;
  }
  EXPECT_FALSE(fs::exists(prefix / "include/fastdds")) << "fastddsgen's headers belong under include/marc/generated";
  const std::string src = MARC_SOURCE_DIR;
  const bool hide = run({"/usr/bin/unshare", "-m", "--propagation", "private", "/bin/sh", "-c",
                         "mount -t tmpfs marc-probe '" + src + "'"},
                        d / "probe.out") == 0;
  const auto domain = marc::test::lease_domain();
  const std::string dom = std::to_string(domain.id()), p = prefix.string(), cmake = MARC_CMAKE;
  // The odometer waits for 500 estimates (60 s at most) while the mission runs; its exit code is
  // the script's unless the mission failed (exit 96). 97: the source tree was still visible.
  const std::string script = std::string(hide ? "mount -t tmpfs marc-hidden '" + src + "' && ! test -e '" + src +
                                                    "/CMakeLists.txt' || exit 97; "
                                              : "") +
                             "cd / && '" + cmake + "' -S '" + p + "/share/doc/marc/examples/odometer' -B '" +
                             (d / "odo").string() + "' -DCMAKE_PREFIX_PATH='" + p + "' && '" + cmake + "' --build '" +
                             (d / "odo").string() + "' -j2 && '" + cmake + "' --install '" + (d / "odo").string() +
                             "' --prefix '" + p + "' || exit 95; '" + p + "/bin/marc-odometer' --domain " + dom +
                             " --count 500 --timeout 60 & o=$!; sleep 1; '" + p +
                             "/bin/marc' launch fbl-lockstep --domain " + dom + " --log-dir '" + (d / "logs").string() +
                             "' > '" + (d / "launch.out").string() + "' 2>&1 || { kill $o; exit 96; }; wait $o";
  const std::vector<std::string> argv =
      hide ? std::vector<std::string>{"/usr/bin/unshare", "-m", "--propagation", "private", "/bin/sh", "-c", script}
           : std::vector<std::string>{"/bin/sh", "-c", script};
  const int rc = run(argv, d / "agent.out", 240s);
  ASSERT_NE(rc, 97) << "the source tree was still visible: " << both(d / "agent.out");
  ASSERT_NE(rc, 96) << "the mission failed: " << slurp(d / "launch.out");
  ASSERT_NE(rc, 95) << "the example did not build against the installed package: " << both(d / "agent.out");
  ASSERT_EQ(rc, 0) << both(d / "agent.out");
  const std::string out = slurp(d / "agent.out");
  EXPECT_NE(out.find("QoS file " + p + "/share/marc/qos/marc.qos.yaml"), std::string::npos) << out;
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(out, m, std::regex(R"(odometer: 500 estimates, steps (\d+)\.\.(\d+), moved ([0-9.]+) m)")))
      << out;
  // 500 estimates over about as many steps: a best-effort reader may miss one under load, and a
  // step the lockstep recovery re-sent comes twice (seen: steps 0..498, under two busy loops).
  EXPECT_NEAR(std::stoi(m[2].str()) - std::stoi(m[1].str()), 499, 50) << out;
  EXPECT_GT(std::stod(m[3].str()), 5.0) << out;  // ~9.9 m in the mission's first 5 s
  EXPECT_NE(slurp(d / "launch.out").find("reached"), std::string::npos) << slurp(d / "launch.out");
  if (!hide) std::printf("note: mount namespaces not allowed here; built with the source tree visible\n");
  fs::remove_all(d);
}

TEST(Install, TheDebianPackageDependsOnTheRuntimeLibrariesAndRunsExtracted) {
  const fs::path d = scratch();
  ASSERT_EQ(run({MARC_CPACK, "-G", "DEB", "-B", (d / "pkg").string(), "--config",
                 std::string(MARC_BUILD_DIR) + "/CPackConfig.cmake"},
                d / "cpack.out", 600s),
            0)
      << both(d / "cpack.out");
  fs::path deb, dev;
  for (const auto& e : fs::directory_iterator(d / "pkg")) {
    const std::string n = e.path().filename().string();
    if (n.rfind("marc_0.1.0_", 0) == 0 && e.path().extension() == ".deb") deb = e.path();
    if (n.rfind("marc-dev_0.1.0_", 0) == 0 && e.path().extension() == ".deb") dev = e.path();
  }
  ASSERT_FALSE(deb.empty()) << both(d / "cpack.out");
  ASSERT_FALSE(dev.empty()) << both(d / "cpack.out");
  // marc-dev: the headers, libraries and CMake package, on top of marc and the -dev packages.
  ASSERT_EQ(run({"/usr/bin/dpkg-deb", "-f", dev.string(), "Depends"}, d / "dev_depends.out"), 0);
  for (const char* pkg : {"marc (= 0.1.0)", "libfastrtps-dev", "cyclonedds-dev", "libeigen3-dev"}) {
    EXPECT_NE(slurp(d / "dev_depends.out").find(pkg), std::string::npos) << pkg << ": " << slurp(d / "dev_depends.out");
  }
  ASSERT_EQ(run({"/usr/bin/dpkg-deb", "-c", dev.string()}, d / "dev_list.out"), 0);
  EXPECT_NE(slurp(d / "dev_list.out").find("./usr/lib/cmake/marc/marcConfig.cmake"), std::string::npos);
  EXPECT_EQ(slurp(d / "dev_list.out").find("./usr/bin/"), std::string::npos) << "binaries belong to marc";
  ASSERT_EQ(run({"/usr/bin/dpkg-deb", "-c", deb.string()}, d / "list_deb.out"), 0);
  EXPECT_EQ(slurp(d / "list_deb.out").find("./usr/include/"), std::string::npos) << "headers belong to marc-dev";
  ASSERT_EQ(run({"/usr/bin/dpkg-deb", "-f", deb.string(), "Depends"}, d / "depends.out"), 0) << both(d / "depends.out");
  const std::string dep = slurp(d / "depends.out");
  // The two vendors' runtime libraries and the ones our code links (by their Debian names).
  for (const char* lib : {"libfastrtps2.9", "libddsc0", "libyaml-cpp0.7", "libsqlite3-0", "libzstd1", "liblz4-1"}) {
    EXPECT_NE(dep.find(lib), std::string::npos) << lib << " not in Depends: " << dep;
  }
  EXPECT_EQ(dep.find("-dev"), std::string::npos) << "a build package in Depends: " << dep;
  ASSERT_EQ(run({"/usr/bin/dpkg-deb", "-x", deb.string(), (d / "root").string()}, d / "x.out"), 0) << both(d / "x.out");
  const fs::path marc = d / "root/usr/bin/marc";
  ASSERT_EQ(run({marc.string(), "launch", "--list"}, d / "list.out"), 0) << both(d / "list.out");
  EXPECT_NE(slurp(d / "list.out").find("agents-realtime"), std::string::npos) << slurp(d / "list.out");
  EXPECT_TRUE(fs::exists(d / "root/usr/share/marc/qos/marc.qos.yaml"));
  fs::remove_all(d);
}

}  // namespace

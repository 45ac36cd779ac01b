// marc::security's keystore: init / create / check on a scratch directory; the signed documents
// verified with OpenSSL's own command line as well as with check(); every broken file found
// with its name and its fix.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "marc/bus/security.hpp"
#include "marc/security/keystore.hpp"

namespace fs = std::filesystem;
namespace sec = marc::security;
using marc::bus::Vendor;

namespace {

struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& n)
      : dir(fs::temp_directory_path() / ("marc_keystore_test_" + std::to_string(::getpid()) + "_" + n)) {
    fs::remove_all(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
  std::string str() const { return dir.string(); }
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const std::vector<sec::Enclave> kEnclaves{{"planner", "planner"}, {"marc-record", "observer"}};

std::string problems_text(const std::vector<sec::Problem>& ps) {
  std::string s;
  for (const auto& p : ps) s += p.file + ": " + p.what + " (" + p.fix + ")\n";
  return s;
}

bool mentions(const std::vector<sec::Problem>& ps, const std::string& file_part, const std::string& what_part) {
  for (const auto& p : ps) {
    if (p.file.find(file_part) != std::string::npos && p.what.find(what_part) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST(Keystore, InitCreateCheckGivesEveryEnclaveAVerifiedIdentityOnBothVendors) {
  Scratch ks("ok");
  sec::init(ks.str());
  EXPECT_EQ((fs::status(ks.dir / "private" / "identity_ca.key").permissions() & fs::perms::others_read),
            fs::perms::none);
  const auto made = sec::create(ks.str(), kEnclaves);
  EXPECT_EQ(made.size(), 1U + 2U * 2U);  // governance + 2 enclaves x 2 vendors
  const auto problems = sec::check(ks.str(), kEnclaves);
  EXPECT_TRUE(problems.empty()) << problems_text(problems);
  // What the bus reads: the six files, absolute.
  const auto f = marc::bus::security_files(ks.str(), "planner", Vendor::kFastDds);
  EXPECT_EQ(f.certificate, (fs::absolute(ks.dir) / "enclaves/planner/fastdds/cert.pem").string());
  // The permissions name the certificate's subject and grant the planner's topics only.
  const std::string xml = slurp(ks.dir / "enclaves/planner/cyclonedds/permissions.xml");
  EXPECT_NE(xml.find("<subject_name>" + sec::subject_for("planner", Vendor::kCycloneDds) + "</subject_name>"),
            std::string::npos)
      << xml;
  const auto pub_from = xml.find("<publish>"), pub_to = xml.find("</publish>");
  ASSERT_NE(pub_to, std::string::npos) << xml;
  const std::string publish = xml.substr(pub_from, pub_to - pub_from);
  EXPECT_NE(publish.find("<topic>marc/control/controller</topic>"), std::string::npos) << xml;
  EXPECT_EQ(publish.find("<topic>marc/control/wheel_command</topic>"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("<topic>marc/sensors/gps</topic>"), std::string::npos) << "the planner may not touch GPS";
  // OpenSSL's command line agrees (a second, independent reader of the S/MIME and the chain).
  if (std::system("command -v openssl > /dev/null") == 0) {
    const std::string pub = (ks.dir / "public").string();
    const std::string p7s = (ks.dir / "enclaves/planner/fastdds/permissions.p7s").string();
    EXPECT_EQ(std::system(("openssl smime -verify -text -in " + p7s + " -CAfile " + pub +
                           "/permissions_ca.pem -out /dev/null 2>/dev/null")
                              .c_str()),
              0);
    EXPECT_EQ(std::system(("openssl verify -CAfile " + pub + "/identity_ca.pem " +
                           (ks.dir / "enclaves/planner/fastdds/cert.pem").string() + " > /dev/null 2>&1")
                              .c_str()),
              0);
  }
}

TEST(Keystore, InitNeverReplacesACaAndCreateWithoutCasSaysToInit) {
  Scratch ks("twice");
  EXPECT_THROW(sec::create(ks.str(), kEnclaves), std::runtime_error);
  try {
    sec::create(ks.str(), kEnclaves);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("marc security init"), std::string::npos) << e.what();
  }
  sec::init(ks.str());
  const std::string ca = slurp(ks.dir / "public" / "identity_ca.pem");
  EXPECT_THROW(sec::init(ks.str()), std::runtime_error);
  EXPECT_EQ(slurp(ks.dir / "public" / "identity_ca.pem"), ca);
}

TEST(Keystore, CheckFindsExpiredAndNotYetValidIdentitiesAndMissingFiles) {
  Scratch ks("time");
  sec::init(ks.str());
  sec::CreateOptions old;
  old.validity.not_before = std::time(nullptr) - 10 * 86400;
  old.validity.days = 1;
  sec::create(ks.str(), kEnclaves, old);
  auto p = sec::check(ks.str(), kEnclaves);
  EXPECT_TRUE(mentions(p, "planner/cyclonedds/cert.pem", "expired")) << problems_text(p);
  sec::CreateOptions later;
  later.validity.not_before = std::time(nullptr) + 5 * 86400;
  sec::create(ks.str(), kEnclaves, later);
  p = sec::check(ks.str(), kEnclaves);
  EXPECT_TRUE(mentions(p, "planner/fastdds/cert.pem", "not valid yet")) << problems_text(p);
  // A process of the system the keystore was not made for.
  p = sec::check(ks.str(), {{"control.1", "control"}});
  EXPECT_TRUE(mentions(p, "control.1/cyclonedds/cert.pem", "missing")) << problems_text(p);
  EXPECT_NE(p.front().fix.find("marc security create"), std::string::npos);
  try {
    (void)marc::bus::security_files(ks.str(), "control.1", Vendor::kCycloneDds);
    FAIL() << "no identity, no error";
  } catch (const marc::bus::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("control.1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("marc security create"), std::string::npos) << e.what();
  }
}

TEST(Keystore, CheckFindsForeignSignedPermissionsAForeignCertificateAndAKeyOfAnotherIdentity) {
  Scratch a("a"), b("b");
  sec::init(a.str());
  sec::init(b.str(), "other");
  sec::create(a.str(), kEnclaves);
  sec::create(b.str(), kEnclaves);
  const fs::path pa = a.dir / "enclaves/planner/cyclonedds", pb = b.dir / "enclaves/planner/cyclonedds";
  const auto over = fs::copy_options::overwrite_existing;
  // Permissions for the same subject, signed by the other keystore's permissions CA.
  fs::copy_file(pb / "permissions.p7s", pa / "permissions.p7s", over);
  // A certificate (and its key) of the other identity CA, with a real process's name.
  const fs::path fa = a.dir / "enclaves/planner/fastdds", fb = b.dir / "enclaves/planner/fastdds";
  fs::copy_file(fb / "cert.pem", fa / "cert.pem", over);
  fs::copy_file(fb / "key.pem", fa / "key.pem", over);
  // The recorder's certificate with the planner's key.
  fs::copy_file(a.dir / "enclaves/planner/cyclonedds/key.pem", a.dir / "enclaves/marc-record/cyclonedds/key.pem", over);
  const auto p = sec::check(a.str(), kEnclaves);
  EXPECT_TRUE(mentions(p, "planner/cyclonedds/permissions.p7s", "not the permissions CA's")) << problems_text(p);
  EXPECT_TRUE(mentions(p, "planner/fastdds/cert.pem", "not accepted by the keystore's identity CA"))
      << problems_text(p);
  EXPECT_TRUE(mentions(p, "marc-record/cyclonedds/key.pem", "is not the key of")) << problems_text(p);
  EXPECT_EQ(p.size(), 3U) << problems_text(p);
}

TEST(Keystore, CycloneSubjectsHashBelowTheFastDdsOnesSoCycloneStartsEveryMixedHandshake) {
  for (const std::string name : {"plant", "estimator", "navigator", "monitor", "planner", "control.1", "control.2",
                                 "control.3", "control.4", "planner.standby", "launch", "marc-record"}) {
    const std::string cy = sec::subject_for(name, Vendor::kCycloneDds);
    const std::string fa = sec::subject_for(name, Vendor::kFastDds);
    EXPECT_LT(sec::subject_hash_first_byte(cy), 0x80U) << cy;
    EXPECT_GE(sec::subject_hash_first_byte(fa), 0x80U) << fa;
    EXPECT_EQ(cy.rfind("CN=" + name + ".cyclonedds.", 0), 0U) << cy;
    EXPECT_EQ(sec::subject_for(name, Vendor::kCycloneDds), cy) << "not deterministic";
  }
}

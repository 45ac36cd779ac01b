// Vendor and domain selection: --dds, else MARC_DDS_VENDOR, else the default.
#include <gtest/gtest.h>

#include <cstdlib>

#include "marc/bus/bus.hpp"

using namespace marc::bus;

TEST(Vendor, CliBeatsEnvironmentBeatsDefault) {
  ::unsetenv("MARC_DDS_VENDOR");
  EXPECT_EQ(resolve_vendor(std::nullopt), kDefaultVendor);
  ::setenv("MARC_DDS_VENDOR", "fastdds", 1);
  EXPECT_EQ(resolve_vendor(std::nullopt), Vendor::kFastDds);
  EXPECT_EQ(resolve_vendor(std::string("cyclonedds")), Vendor::kCycloneDds);
  ::setenv("MARC_DDS_VENDOR", "opendds", 1);
  try {
    resolve_vendor(std::nullopt);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "MARC_DDS_VENDOR: unknown DDS vendor 'opendds'; use fastdds, cyclonedds "
                 "or memory (in-process only)");
  }
  EXPECT_EQ(resolve_vendor(std::string("memory")), Vendor::kMemory);
  EXPECT_EQ(to_string(Vendor::kMemory), "memory");
  ::unsetenv("MARC_DDS_VENDOR");
}

TEST(Vendor, DomainFromCliOrEnvironmentIsRangeChecked) {
  ::unsetenv("MARC_DOMAIN");
  EXPECT_EQ(resolve_domain(std::nullopt), 0);
  EXPECT_EQ(resolve_domain(7), 7);
  ::setenv("MARC_DOMAIN", "12", 1);
  EXPECT_EQ(resolve_domain(std::nullopt), 12);
  ::setenv("MARC_DOMAIN", "12x", 1);
  EXPECT_THROW(resolve_domain(std::nullopt), ConfigError);
  ::unsetenv("MARC_DOMAIN");
  EXPECT_THROW(resolve_domain(233), ConfigError);
  EXPECT_THROW(resolve_domain(-1), ConfigError);
}

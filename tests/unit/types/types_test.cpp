// The generic algorithms over the generated reflection: validation, JSON, CDR, patterns.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "marc/types/types.hpp"

using namespace marc;

TEST(Types, RegistryHasEveryStructOnce) {
  const auto& reg = types::type_registry();
  EXPECT_GE(reg.size(), 17u);
  for (const auto& e : reg) {
    EXPECT_EQ(types::find_type(e.name), &e) << e.name;
    EXPECT_EQ(e.name.substr(0, 6), "marc::") << e.name;
  }
  EXPECT_EQ(types::find_type("marc::nope::Nope"), nullptr);
  EXPECT_TRUE(types::entry_of<agents::AgentStatus>().keyed);
  EXPECT_FALSE(types::entry_of<sensors::GpsSample>().keyed);
}

TEST(Types, PatternsValidateAndSurviveCdrAndJsonForEveryType) {
  for (const auto& e : types::type_registry()) {
    for (std::uint64_t seed = 0; seed < 6; ++seed) {
      SCOPED_TRACE(std::string(e.name) + " seed " + std::to_string(seed));
      void* a = e.create();
      void* b = e.create();
      void* c = e.create();
      e.fill(a, seed);
      std::string why;
      EXPECT_TRUE(e.validate(a, &why)) << why;
      std::vector<std::uint8_t> bytes;
      ASSERT_TRUE(e.serialize(a, bytes));
      ASSERT_GE(bytes.size(), 4u);
      EXPECT_EQ(bytes[0], 0x00);  // CDR_LE encapsulation: classic CDR (XCDR1), little endian
      EXPECT_EQ(bytes[1], 0x01);
      ASSERT_TRUE(e.deserialize(bytes.data(), bytes.size(), b));
      EXPECT_TRUE(e.equal(a, b));
      ASSERT_TRUE(e.from_json(e.to_json(a), c, &why)) << why;
      EXPECT_TRUE(e.equal(a, c));
      // A truncated buffer is an error, not a crash.
      if (bytes.size() > 8) {
        void* d = e.create();
        e.fill(d, seed + 1);
        const bool ok = e.deserialize(bytes.data(), bytes.size() / 2, d);
        if (ok) {
          EXPECT_FALSE(e.equal(a, d));  // cannot have read the whole sample
        }
        e.destroy(d);
      }
      e.destroy(a);
      e.destroy(b);
      e.destroy(c);
    }
  }
}

TEST(Types, ValidationNamesTheFieldAndTheProblem) {
  sensors::EncoderSample s;
  s.wheel(1);
  std::string why;
  EXPECT_TRUE(types::validate(s, &why));
  s.omega(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(types::validate(s, &why));
  EXPECT_EQ(why, "field 'omega' = nan: not a finite number");
  s.omega(1.0);
  s.wheel(7);
  EXPECT_FALSE(types::validate(s, &why));
  EXPECT_EQ(why, "field 'wheel' = 7: outside [1, 4]");
  s.wheel(4);
  s.stamp().sim_time(-std::numeric_limits<double>::infinity());
  EXPECT_FALSE(types::validate(s, &why));
  EXPECT_EQ(why, "field 'stamp.sim_time' = -inf: not a finite number");
}

TEST(Types, ValidationChecksArraysSequencesAndEnums) {
  estimation::StateEstimate e;
  EXPECT_TRUE(types::validate(e));
  e.covariance_diag()[7] = -1.0;  // a variance below 0
  std::string why;
  EXPECT_FALSE(types::validate(e, &why));
  EXPECT_NE(why.find("covariance_diag"), std::string::npos) << why;

  control::Controller c;
  c.inputs(5), c.hidden(4), c.outputs(4);
  c.weights().assign(1025, 0.0);  // bound is 1024
  EXPECT_FALSE(types::validate(c, &why));
  EXPECT_NE(why.find("bound is 1024"), std::string::npos) << why;
  c.weights().assign(10, 0.0);
  c.weights()[3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(types::validate(c, &why));

  agents::AgentCommand cmd;
  cmd.kind(static_cast<agents::CommandKind>(99));  // what a corrupt peer could send
  EXPECT_FALSE(types::validate(cmd, &why));
  EXPECT_NE(why.find("not a value of enum marc::agents::CommandKind"), std::string::npos) << why;
}

TEST(Types, FromJsonRejectsUnknownFieldsWrongTypesAndLongStrings) {
  agents::AgentCommand c;
  std::string why;
  EXPECT_TRUE(types::from_json(nlohmann::json{{"kind", "CMD_LEARN"}, {"target", "control.1"}}, c, &why)) << why;
  EXPECT_EQ(c.kind(), agents::CMD_LEARN);
  EXPECT_EQ(c.target().to_string(), "control.1");
  const agents::AgentCommand before = c;
  EXPECT_FALSE(types::from_json(nlohmann::json{{"kind", "CMD_FLY"}}, c, &why));
  EXPECT_NE(why.find("not one of CMD_TASK_ENABLE"), std::string::npos) << why;
  EXPECT_FALSE(types::from_json(nlohmann::json{{"colour", 1}}, c, &why));
  EXPECT_NE(why.find("unknown field 'colour'"), std::string::npos) << why;
  EXPECT_FALSE(types::from_json(nlohmann::json{{"seq", "x"}}, c, &why));
  EXPECT_FALSE(types::from_json(nlohmann::json{{"target", std::string(40, 'x')}}, c, &why));
  EXPECT_NE(why.find("bound is 32"), std::string::npos) << why;
  EXPECT_FALSE(types::from_json(nlohmann::json{{"max_episodes", 200000}}, c, &why));  // @range
  EXPECT_TRUE(c == before) << "a refused input changed the stored value";
}

TEST(Types, IdlTextIsEmbeddedForRecordings) {
  const auto t = types::idl_text();
  EXPECT_NE(t.find("struct EncoderSample"), std::string::npos);
  EXPECT_NE(t.find("module agents"), std::string::npos);
}

// Every type's own schema (issue 22 item 3): it defines the type and what it uses, and no other
// top-level struct; the layout hashes tell the 20 types apart.
TEST(Types, EachTypeHasItsOwnSchemaAndLayoutHash) {
  std::set<std::uint64_t> hashes;
  for (const auto& e : types::type_registry()) {
    const std::string name(e.name);
    const std::string last = name.substr(name.rfind("::") + 2);
    const std::string idl(e.schema_idl);
    EXPECT_NE(idl.find("@final struct " + last + " {"), std::string::npos) << name << "\n" << idl;
    EXPECT_EQ(idl.find("//"), std::string::npos) << name;  // no comments
    EXPECT_LT(idl.size(), 2000u) << name;                  // the whole IDL is 17 KB
    EXPECT_NE(e.layout_hash, 0u) << name;
    hashes.insert(e.layout_hash);
  }
  EXPECT_EQ(hashes.size(), types::type_registry().size());
  // What a type uses comes first, fully scoped; what it does not use is not there.
  const std::string c(types::entry_of<control::Controller>().schema_idl);
  const auto stamp = c.find("@final struct Stamp {"), origin = c.find("enum ControllerOrigin {"),
             self = c.find("@final struct Controller {");
  ASSERT_NE(stamp, std::string::npos) << c;
  ASSERT_NE(origin, std::string::npos) << c;
  EXPECT_LT(stamp, self);
  EXPECT_LT(origin, self);
  EXPECT_NE(c.find("marc::control::ControllerOrigin origin;"), std::string::npos) << c;
  EXPECT_NE(c.find("sequence<double, 1024> weights;"), std::string::npos) << c;
  EXPECT_NE(c.find("@key uint32 id;"), std::string::npos) << c;
  EXPECT_EQ(c.find("struct StateEstimate"), std::string::npos) << c;
}

// TypeEntry::key_hash is the instance a sample belongs to (the memory bus keeps history per
// instance by it): for every keyed type, samples with the same @key values and different payloads
// hash alike, samples with different keys apart; a type without keys hashes to 0.
template <class T>
void check_key_hash(std::string& problems) {
  const auto& e = types::entry_of<T>();
  std::vector<std::string> keys;
  T probe;
  types::Reflect<T>::visit(probe, [&](const types::FieldInfo& fi, const auto&) {
    if (fi.key) keys.push_back(fi.name);
  });
  if (!types::Reflect<T>::kKeyed) {
    types::fill_pattern(probe, 3);
    if (e.key_hash(&probe) != 0) problems += std::string(e.name) + ": unkeyed, hash not 0\n";
    return;
  }
  int apart = 0;
  for (std::uint64_t seed = 1; seed < 20; ++seed) {
    T a, b;
    types::fill_pattern(a, seed);
    types::fill_pattern(b, seed + 100);
    auto jc = types::to_json(b);
    const auto ja = types::to_json(a);
    bool same_key = true;
    for (const auto& k : keys) {
      same_key = same_key && ja.at(k) == jc.at(k);
      jc[k] = ja.at(k);
    }
    T c = b;
    std::string why;
    if (!types::from_json(jc, c, &why)) {
      problems += std::string(e.name) + ": " + why + "\n";
      return;
    }
    if (e.key_hash(&a) != e.key_hash(&c)) problems += std::string(e.name) + ": same key, hashes differ\n";
    if (!same_key) {
      ++apart;
      if (e.key_hash(&a) == e.key_hash(&b)) problems += std::string(e.name) + ": keys differ, hashes equal\n";
    }
  }
  if (apart == 0) problems += std::string(e.name) + ": no two patterns with different keys\n";
}

TEST(KeyHash, TellsTheInstancesOfEveryKeyedTypeApartAndIsZeroWithoutKeys) {
  std::string problems;
  int keyed = 0;
#define MARC_K(T) check_key_hash<T>(problems), keyed += types::Reflect<T>::kKeyed ? 1 : 0;
  MARC_FOR_EACH_TYPE(MARC_K)
#undef MARC_K
  EXPECT_EQ(keyed, 4);  // AgentStatus, WheelCommand, Controller, EncoderSample
  EXPECT_TRUE(problems.empty()) << problems;
}

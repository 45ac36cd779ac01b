#include "marc/bridge/well_known.hpp"

#include <cmath>
#include <memory>

#include <nlohmann/json.hpp>

#include "marc/bus/topics.hpp"

namespace marc::bridge {

namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kA = 6378137.0;          // WGS-84 semi-major axis, m
constexpr double kE2 = 6.69437999014e-3;  // WGS-84 first eccentricity squared
constexpr std::size_t kMaxPath = 2000;    // ~250 KB of JSON per path message at most
constexpr double kPathStep = 0.05;        // m between kept poses
constexpr std::uint64_t kPathEvery = 50;  // estimates between two path messages (2 Hz at 100 Hz)

// JSON Schema pieces (draft 2020-12 keywords only where needed).
json num() { return {{"type", "number"}}; }
json obj(std::initializer_list<std::pair<const char*, json>> props) {
  json p = json::object(), req = json::array();
  for (const auto& [k, v] : props) {
    p[k] = v;
    req.push_back(k);
  }
  return {{"type", "object"}, {"properties", p}, {"required", req}};
}
json time_schema() { return obj({{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}); }
json vec3() { return obj({{"x", num()}, {"y", num()}, {"z", num()}}); }
json quat() { return obj({{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}}); }
json pose_schema() { return obj({{"position", vec3()}, {"orientation", quat()}}); }
std::string titled(json s, const std::string& name) {
  s["title"] = name;
  return s.dump();
}

json stamp(std::uint64_t ns) { return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}}; }
json pose(double x, double y, double theta) {
  return {{"position", {{"x", x}, {"y", y}, {"z", 0.0}}},
          {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(theta / 2)}, {"w", std::cos(theta / 2)}}}};
}

}  // namespace

WellKnown::WellKnown(double origin_lat_deg, double origin_lon_deg) : lat0_(origin_lat_deg), lon0_(origin_lon_deg) {}

const std::vector<WellKnownChannel>& WellKnown::channels() {
  static const std::vector<WellKnownChannel> c{
      {"/foxglove/pose", "foxglove.PoseInFrame",
       titled(obj({{"timestamp", time_schema()}, {"frame_id", {{"type", "string"}}}, {"pose", pose_schema()}}),
              "foxglove.PoseInFrame")},
      {"/foxglove/tf", "foxglove.FrameTransform",
       titled(obj({{"timestamp", time_schema()},
                   {"parent_frame_id", {{"type", "string"}}},
                   {"child_frame_id", {{"type", "string"}}},
                   {"translation", vec3()},
                   {"rotation", quat()}}),
              "foxglove.FrameTransform")},
      {"/foxglove/path", "foxglove.PosesInFrame",
       titled(obj({{"timestamp", time_schema()},
                   {"frame_id", {{"type", "string"}}},
                   {"poses", {{"type", "array"}, {"items", pose_schema()}}}}),
              "foxglove.PosesInFrame")},
      {"/foxglove/gps", "foxglove.LocationFix",
       titled(obj({{"timestamp", time_schema()},
                   {"frame_id", {{"type", "string"}}},
                   {"latitude", num()},
                   {"longitude", num()},
                   {"altitude", num()},
                   {"position_covariance", {{"type", "array"}, {"items", num()}, {"minItems", 9}, {"maxItems", 9}}},
                   {"position_covariance_type", {{"type", "integer"}, {"enum", {0, 1, 2, 3}}}}}),
              "foxglove.LocationFix")},
  };
  return c;
}

std::vector<Derived> WellKnown::on_estimate(const estimation::StateEstimate& e, std::uint64_t time_ns) {
  std::vector<Derived> out;
  const double x = e.x(), y = e.y(), th = e.theta();
  out.push_back({kPose, json{{"timestamp", stamp(time_ns)}, {"frame_id", "map"}, {"pose", pose(x, y, th)}}.dump()});
  out.push_back({kTf, json{{"timestamp", stamp(time_ns)},
                           {"parent_frame_id", "map"},
                           {"child_frame_id", "base_link"},
                           {"translation", {{"x", x}, {"y", y}, {"z", 0.0}}},
                           {"rotation", {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(th / 2)}, {"w", std::cos(th / 2)}}}}
                          .dump()});
  if (path_.empty() || std::hypot(x - path_.back().x, y - path_.back().y) >= kPathStep) {
    if (path_.size() >= kMaxPath) {
      std::vector<Pose2> half;
      half.reserve(kMaxPath / 2 + 1);
      for (std::size_t i = 0; i < path_.size(); i += 2) half.push_back(path_[i]);
      path_.swap(half);
    }
    path_.push_back({x, y, th});
  }
  if (estimates_++ % kPathEvery == 0) {
    json poses = json::array();
    for (const auto& p : path_) poses.push_back(pose(p.x, p.y, p.theta));
    out.push_back({kPath, json{{"timestamp", stamp(time_ns)}, {"frame_id", "map"}, {"poses", poses}}.dump()});
  }
  return out;
}

std::vector<Derived> WellKnown::on_gps(const sensors::GpsSample& g, std::uint64_t time_ns) const {
  // Flat earth about the origin: metres north / east over the meridian / prime-vertical radii.
  const double lat0 = lat0_ * kPi / 180.0;
  const double s = std::sin(lat0);
  const double w = std::sqrt(1.0 - kE2 * s * s);
  const double rn = kA * (1.0 - kE2) / (w * w * w);  // meridian radius
  const double re = kA / w;                          // prime vertical radius
  const double east = g.position()[0], north = g.position()[1], up = g.position()[2];
  const double lat = lat0_ + (north / rn) * 180.0 / kPi;
  const double lon = lon0_ + (east / (re * std::cos(lat0))) * 180.0 / kPi;
  json cov = json::array();
  for (int i = 0; i < 9; ++i) cov.push_back(0.0);
  return {{kGps, json{{"timestamp", stamp(time_ns)},
                      {"frame_id", "gps"},
                      {"latitude", lat},
                      {"longitude", lon},
                      {"altitude", up},
                      {"position_covariance", cov},
                      {"position_covariance_type", 0}}
                     .dump()}};
}

record::RecorderDerived recorder_derived(double origin_lat_deg, double origin_lon_deg) {
  record::RecorderDerived d;
  const std::string estimate(topics::kEstimate.name), gps(topics::kGps.name);
  d.sources = {estimate, gps};
  for (const auto& c : WellKnown::channels())
    d.channels.push_back({c.topic, c.schema_name, "jsonschema", c.schema, "json"});
  auto wk = std::make_shared<WellKnown>(origin_lat_deg, origin_lon_deg);
  d.derive = [wk, estimate](const std::string& topic, const void* sample, std::uint64_t log_ns) {
    const std::vector<Derived> made =
        topic == estimate ? wk->on_estimate(*static_cast<const estimation::StateEstimate*>(sample), log_ns)
                          : wk->on_gps(*static_cast<const sensors::GpsSample*>(sample), log_ns);
    std::vector<std::pair<std::size_t, std::string>> out;
    out.reserve(made.size());
    for (const auto& m : made) out.emplace_back(m.channel, m.json);
    return out;
  };
  return d;
}

}  // namespace marc::bridge

// marc::bridge::WellKnown — derived channels in Foxglove's well-known schemas (`--foxglove`,
// docs/live-view.md), JSON-encoded, so that Foxglove's 3D and Map panels draw the rover:
//
//   /foxglove/pose  foxglove.PoseInFrame     the estimate (x, y, θ) in frame "map" (x east, y north)
//   /foxglove/tf    foxglove.FrameTransform  map -> base_link, the same pose
//   /foxglove/path  foxglove.PosesInFrame    the estimated path so far: a pose every 5 cm of
//                                            travel, at most 2,000 (every other one dropped when
//                                            full), sent every 50th estimate
//   /foxglove/gps   foxglove.LocationFix     the GPS position (ENU metres) as latitude/longitude
//                                            about an origin (flat earth, WGS-84 radii)
//
// The JSON schemas it advertises carry the well-known schemas' field names and types (from
// foxglove/schemas, github.com/foxglove/schemas); Bridge.* checks every message against the
// definitions of the registry's @foxglove/schemas. No DDS: samples in, JSON text out.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "marc/record/recorder.hpp"
#include "marc/types/types.hpp"

namespace marc::bridge {

struct WellKnownChannel {
  std::string topic, schema_name, schema;  ///< schema: JSON Schema text (encoding "jsonschema")
};

struct Derived {
  std::size_t channel;  ///< index into WellKnown::channels()
  std::string json;
};

class WellKnown {
 public:
  enum Index : std::size_t { kPose = 0, kTf = 1, kPath = 2, kGps = 3 };
  /// origin: the latitude and longitude (degrees) of the ENU origin, for /foxglove/gps.
  explicit WellKnown(double origin_lat_deg = 0.0, double origin_lon_deg = 0.0);
  static const std::vector<WellKnownChannel>& channels();
  /// time_ns: the message's time (the bridge: its DDS reception time).
  std::vector<Derived> on_estimate(const estimation::StateEstimate& e, std::uint64_t time_ns);
  std::vector<Derived> on_gps(const sensors::GpsSample& g, std::uint64_t time_ns) const;
  std::size_t path_size() const { return path_.size(); }

 private:
  struct Pose2 {
    double x, y, theta;
  };
  double lat0_, lon0_;
  std::vector<Pose2> path_;
  std::uint64_t estimates_ = 0;
};

/// The same channels for `marc record --foxglove`: the recorder writes them beside the topics
/// they come from (RecorderOptions::derived), JSON with their JSON Schemas.
record::RecorderDerived recorder_derived(double origin_lat_deg, double origin_lon_deg);

}  // namespace marc::bridge

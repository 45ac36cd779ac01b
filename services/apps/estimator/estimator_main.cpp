// marc_estimator: per-side encoder Kalman filters + the 16-state EKF as a DDS participant.
// The logic: marc::apps::Estimator (services/apps/estimator/include/marc/apps/estimator.hpp).
#include "marc/apps/estimator.hpp"

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"estimator", common::Role::ROLE_ESTIMATOR};
  return service::run(argc, argv, "marc_estimator: encoder filters + 16-state EKF on DDS", opt, {},
                      [&](service::Context& ctx) {
                        apps::Estimator e(ctx);
                        return e.run();
                      });
}

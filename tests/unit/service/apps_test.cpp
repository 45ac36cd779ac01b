// Apps in-process on the memory bus (issue 17): a role's logic run by a test, one pass at a
// time, against the plain library it wraps. No process, no vendor, no sleep.
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "agents_common.hpp"
#include "marc/apps/control.hpp"
#include "marc/apps/estimator.hpp"
#include "marc/apps/fbl.hpp"
#include "marc/apps/monitor.hpp"
#include "marc/apps/navigator.hpp"
#include "marc/apps/planner.hpp"
#include "marc/apps/plant.hpp"
#include "marc/brains/controller.hpp"
#include "marc/bus/memory.hpp"
#include "marc/plant/action_filter.hpp"
#include "marc/plant/kp_tracking.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/plant/tracking.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/runtime.hpp"
#include "support/alloc_counter.hpp"
#include "support/memory_bus.hpp"

using namespace marc;

namespace {

std::shared_ptr<const bus::QosFile> qos() { return test::shipped_qos(); }

// What service::run() builds for a process, for one App in this process: its own memory
// participant, a silent logger, its status, its waker and Drive (waker delivery: the test's
// thread runs every pass).
struct Host {
  Host(int domain, const std::string& agent, common::Role role,
       service::ClockMode clock = service::ClockMode::kRealtime, std::uint64_t seed = 1)
      : opt{agent, role},
        part(bus::make_participant({bus::Vendor::kMemory, domain, agent}, qos())),
        log(agent, std::make_shared<spdlog::sinks::null_sink_mt>()),
        status(*part, opt),
        drive(waker, service::Delivery::kWaker),
        ctx{opt, *part, log, status, waker, drive, &stop} {
    opt.delivery = service::Delivery::kWaker;
    opt.clock = clock;
    opt.clock_name = std::string(service::to_string(clock));
    opt.seed = seed;
  }
  void request_stop() {
    stop = true;
    waker.notify();
  }
  service::Options opt;
  std::unique_ptr<bus::Participant> part;
  spdlog::logger log;
  service::StatusReporter status;
  bus::Waker waker;
  service::Drive drive;
  std::atomic<bool> stop{false};
  service::Context ctx;
};

// Steps before an allocation count starts: the writers of the monitor's streams keep a history
// of 256 steps (stream_kept), whose slots get their buffers while it fills.
constexpr std::uint64_t kWarm = 300;

template <class App>
void pass(App& app, Host& h) {
  service::Drive::Pass p(h.drive);
  app.pass();
}

// A plant's tick of step n: the four encoder readings every step, a GPS fix every 10th, INS
// every 5th, the commands `u`.
sensors::PlantTick tick(std::uint64_t n, const plant::Motor4& u) {
  sensors::PlantTick k;
  k.stamp(service::stamp_of(n));
  std::uint8_t mask = 0;
  if (n > 0) {
    for (std::size_t i = 0; i < 4; ++i) k.enc_omega()[i] = 1.5 + 0.01 * static_cast<double>(i);
    mask |= 0x0f;
    if (n % 10 == 0) {
      k.gps_position({0.02 * static_cast<double>(n), 0.001 * static_cast<double>(n), 0.0});
      mask |= 1u << 4;
    }
    if (n % 5 == 0) {
      k.ins_position({0.02 * static_cast<double>(n), 0.0, 0.0});
      k.ins_heading(0.01);
      mask |= 1u << 5;
    }
  }
  k.samples_mask(mask);
  k.command({u[0], u[1], u[2], u[3]});
  k.run_id(7);
  return k;
}

// An Estimator App on domain `domain`, the test as its plant (the tick writer, the estimate
// reader), and the library's estimator to compare with.
struct EstimatorRig {
  explicit EstimatorRig(int domain)
      : h(domain, "estimator", common::Role::ROLE_ESTIMATOR),
        app(h.ctx),
        plant_p(bus::make_participant({bus::Vendor::kMemory, domain, "plant"}, qos())),
        tick_w(service::make_writer(*plant_p, topics::kTick, service::ClockMode::kRealtime)),
        est_r(*plant_p, std::string(topics::kEstimate.name)),
        reference(plant::Simulation::estimator_config(plant::SimulationConfig{})) {}
  Host h;
  apps::Estimator app;
  std::unique_ptr<bus::Participant> plant_p;
  bus::Writer<sensors::PlantTick> tick_w;
  bus::Reader<estimation::StateEstimate> est_r;
  plant::Estimator reference;
};

TEST(Apps, TheEstimatorAppGivesTheLibrarysEstimateEveryStepAndAPassAllocatesNothing) {
  EstimatorRig rig(11);
  auto& [h, app, plant_p, tick_w, est_r, reference] = rig;
  const plant::Motor4 u{0.3, 0.3, 0.35, 0.35};
  estimation::StateEstimate e;
  std::unique_ptr<test::AllocationScope> measured;
  for (std::uint64_t n = 0; n <= kWarm + 200; ++n) {
    if (n == kWarm) measured = std::make_unique<test::AllocationScope>();
    const sensors::PlantTick t = tick(n, u);
    ASSERT_TRUE(tick_w.write(t));
    pass(app, h);
    ASSERT_TRUE(est_r.take(e)) << "no estimate for step " << n;
    if (n != 0) reference.step(service::sensor_frame(t), u);
    const auto& x = reference.ekf().x();
    ASSERT_EQ(e.stamp().step(), n);
    // Bit-identical: the App adds transport, not arithmetic.
    ASSERT_EQ(e.x(), x[plant::kX]) << "step " << n;
    ASSERT_EQ(e.y(), x[plant::kY]) << "step " << n;
    ASSERT_EQ(e.theta(), x[plant::kTheta]) << "step " << n;
    ASSERT_EQ(e.vx(), x[plant::kVx]) << "step " << n;
    ASSERT_EQ(e.omega(), x[plant::kOmega]) << "step " << n;
  }
  EXPECT_GT(e.vx(), 0.1);  // the run moved: the comparison above compared something
  EXPECT_EQ(measured->allocations(), 0u) << "allocations in 201 passes (tick write, pass, take)";
  EXPECT_EQ(h.status.current().stamp().step(), kWarm + 200);
}

// A tick stamped far in the future (issue 23 §2: one such sample stalled the lockstep, every
// real later tick looking like a re-send of an old step) is refused and counted; the real ticks
// go on being estimated, bit-identical to the library as if it had not come.
TEST(Apps, TheEstimatorRefusesATickFarInTheFutureAndEstimatesTheRealOnesOn) {
  EstimatorRig rig(16);
  auto& [h, app, plant_p, tick_w, est_r, reference] = rig;
  const plant::Motor4 u{0.3, 0.3, 0.35, 0.35};
  estimation::StateEstimate e;
  for (std::uint64_t n = 0; n <= 120; ++n) {
    if (n == 60) {
      ASSERT_TRUE(tick_w.write(tick(100'000'001, {1.0, 1.0, 1.0, 1.0})));  // the forged one
      pass(app, h);
      EXPECT_FALSE(est_r.take(e)) << "an estimate for the forged step";
    }
    const sensors::PlantTick t = tick(n, u);
    ASSERT_TRUE(tick_w.write(t));
    pass(app, h);
    ASSERT_TRUE(est_r.take(e)) << "no estimate for step " << n;
    if (n != 0) reference.step(service::sensor_frame(t), u);
    ASSERT_EQ(e.stamp().step(), n);
    ASSERT_EQ(e.x(), reference.ekf().x()[plant::kX]) << "step " << n;
  }
  EXPECT_EQ(h.status.current().rejected_samples(), 1u);
}

// The four wheel commands of step n on `r` are `filtered`, clamped to [-1, 1] as the Fbl App
// clamps the action filter's overshoot.
void expect_commands(bus::Reader<control::WheelCommand>& r, std::uint64_t n, plant::Motor4 filtered) {
  for (double& x : filtered) x = std::clamp(x, -1.0, 1.0);
  int got = 0;
  control::WheelCommand c;
  while (r.take(c)) {
    ASSERT_EQ(c.stamp().step(), n);
    ASSERT_EQ(c.torque(), filtered[static_cast<std::size_t>(c.wheel() - 1)]) << "step " << n;
    ++got;
  }
  ASSERT_EQ(got, 4) << "step " << n;
}

TEST(Apps, TheFblAppWritesTheFourCommandsOfTheLibraryAndRunStopsOnItsFlag) {
  constexpr int kDomain = 12;
  Host h(kDomain, "fbl", common::Role::ROLE_CONTROL);
  apps::Fbl app(h.ctx);
  auto nav_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "navigator"}, qos());
  auto est_w = service::make_writer(*nav_p, topics::kEstimate, service::ClockMode::kRealtime);
  auto ref_w = service::make_writer(*nav_p, topics::kReference, service::ClockMode::kRealtime);
  bus::Reader<control::WheelCommand> cmd_r(
      *nav_p, std::string(topics::kWheelCommand.name),
      service::topic_qos(nav_p->qos(), topics::kWheelCommand.name, service::ClockMode::kRealtime));

  const plant::SimulationConfig cfg{};
  plant::FblController fbl(cfg.rover, cfg.motor, cfg.fbl);
  plant::ActionFilter filter;
  std::unique_ptr<test::AllocationScope> measured;
  for (std::uint64_t n = 1; n <= kWarm + 100; ++n) {
    if (n == kWarm) measured = std::make_unique<test::AllocationScope>();
    estimation::StateEstimate e;
    e.stamp(service::stamp_of(n));
    e.vx(0.005 * static_cast<double>(n));
    e.omega(0.1 * std::sin(0.05 * static_cast<double>(n)));
    estimation::Reference r;
    r.stamp(service::stamp_of(n));
    r.v_ref(0.8);
    r.omega_ref(0.2);
    ASSERT_TRUE(est_w.write(e));
    ASSERT_TRUE(ref_w.write(r));
    pass(app, h);
    ASSERT_NO_FATAL_FAILURE(
        expect_commands(cmd_r, n, filter.filter(fbl.command(e.vx(), e.omega(), r.v_ref(), r.omega_ref()))));
  }
  EXPECT_EQ(measured->allocations(), 0u) << "allocations in 101 passes";
  // run() is the process's loop: it ends when the flag is set and its waker notified.
  std::thread stopper([&] {
    h.stop = true;
    h.waker.notify();
  });
  EXPECT_EQ(app.run(), 0);
  stopper.join();
}

// Fbl-KP (issue 18): the Fbl App given a track runs Kozlowski & Pazderski's cascade on the
// estimate and the trajectory at the estimate's sim time — the library's commands through the
// action filter, bit for bit, 0 after the track's duration — and a pass still allocates nothing.
TEST(Apps, TheFblAppOnATrackWritesKozlowskiPazderskisCommandsAndAPassAllocatesNothing) {
  constexpr int kDomain = 17;
  Host h(kDomain, "fbl", common::Role::ROLE_CONTROL);
  const plant::TrackTask task = plant::parse_track("circle,duration=3.5");
  apps::Fbl app(h.ctx, task);
  auto nav_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "navigator"}, qos());
  auto est_w = service::make_writer(*nav_p, topics::kEstimate, service::ClockMode::kRealtime);
  auto ref_w = service::make_writer(*nav_p, topics::kReference, service::ClockMode::kRealtime);
  bus::Reader<control::WheelCommand> cmd_r(
      *nav_p, std::string(topics::kWheelCommand.name),
      service::topic_qos(nav_p->qos(), topics::kWheelCommand.name, service::ClockMode::kRealtime));
  const plant::SimulationConfig cfg{};
  plant::KpTrackingController kp(cfg.rover, cfg.motor, plant::kp_config_on_estimate());
  const plant::Trajectory tr(task.trajectory);
  plant::ActionFilter filter;
  std::unique_ptr<test::AllocationScope> measured;
  int zero_steps = 0;
  for (std::uint64_t n = 1; n <= kWarm + 100; ++n) {
    if (n == kWarm) measured = std::make_unique<test::AllocationScope>();
    const double t = 0.01 * static_cast<double>(n);
    estimation::StateEstimate e;
    e.stamp(service::stamp_of(n));
    e.x(0.8 * t);
    e.y(0.02 * std::sin(t));
    e.theta(0.05 * t);
    e.vx(0.8);
    e.omega(0.05);
    estimation::Reference r;  // paces the step; its velocities are not what Fbl-KP follows
    r.stamp(service::stamp_of(n));
    r.v_ref(2.0);
    r.omega_ref(-1.0);
    ASSERT_TRUE(est_w.write(e));
    ASSERT_TRUE(ref_w.write(r));
    pass(app, h);
    plant::Motor4 raw{};
    if (e.stamp().sim_time() < task.duration - 1e-9) {
      plant::RoverVector x;
      x << e.x(), e.y(), e.theta(), e.vx(), e.omega();
      raw = kp.step(e.stamp().sim_time(), x, tr.at(e.stamp().sim_time())).u;
    } else {
      ++zero_steps;
    }
    ASSERT_NO_FATAL_FAILURE(expect_commands(cmd_r, n, filter.filter(raw)));
  }
  EXPECT_EQ(zero_steps, 51);  // steps 350..400: the task is over
  EXPECT_EQ(measured->allocations(), 0u) << "allocations in the passes from step " << kWarm;
}

// A control agent (wheel 2) in-process, the test as its planner (the controller memory, the
// active controller, task enable) and as its estimator and navigator. Its wheel command of every
// step is the library's — brains::ControlAgent with the active controller's weights, through
// wheel 2's channel of the action filter, clamped — bit for bit, 0 once the reference says the
// goal is reached; and a pass allocates nothing (issue 17 item 3: the control agent's pass).
TEST(Apps, TheControlAgentWritesItsPolicysCommandsBitForBitAndAPassAllocatesNothing) {
  constexpr int kDomain = 18;
  constexpr int kWheel = 2;
  Host h(kDomain, "control.2", common::Role::ROLE_CONTROL);
  apps::Control app(h.ctx, kWheel, 0);
  brains::Controller c;
  c.id = "1";
  c.weights.resize(brains::Controller::kWeightsPerAgent * brains::kNumControlAgents);
  for (std::size_t i = 0; i < c.weights.size(); ++i) c.weights[i] = 0.8 * std::sin(0.7 * static_cast<double>(i) + 0.3);
  auto planner_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "planner"}, qos());
  bus::Writer<control::Controller> memory_w(*planner_p, std::string(topics::kControllerMemory.name));
  bus::Writer<control::ActiveController> active_w(*planner_p, std::string(topics::kActiveController.name));
  bus::Writer<agents::AgentCommand> command_w(*planner_p, std::string(topics::kAgentCommand.name));
  ASSERT_TRUE(memory_w.write(agents_common::to_idl(c, 1)));
  control::ActiveController ac;
  ac.controller_id(1);
  ac.version(1);
  ASSERT_TRUE(active_w.write(ac));
  agents::AgentCommand enable;
  enable.seq(1);
  enable.issuer("planner");
  enable.target("*");
  enable.target_role(common::Role::ROLE_CONTROL);
  enable.kind(agents::CommandKind::CMD_TASK_ENABLE);
  ASSERT_TRUE(command_w.write(enable));
  auto nav_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "navigator"}, qos());
  auto est_w = service::make_writer(*nav_p, topics::kEstimate, service::ClockMode::kRealtime);
  auto ref_w = service::make_writer(*nav_p, topics::kReference, service::ClockMode::kRealtime);
  bus::Reader<control::WheelCommand> cmd_r(
      *nav_p, std::string(topics::kWheelCommand.name),
      service::topic_qos(nav_p->qos(), topics::kWheelCommand.name, service::ClockMode::kRealtime));

  brains::ControlAgent reference(kWheel - 1, brains::LearnerParams{}, 99);
  brains::load_controller(c, reference);
  reference.reset_episode();
  plant::ActionFilter filter;
  constexpr std::uint64_t kGoalAt = kWarm + 150;
  std::unique_ptr<test::AllocationScope> measured;
  int nonzero = 0;
  for (std::uint64_t n = 1; n <= kWarm + 200; ++n) {
    if (n == kWarm) measured = std::make_unique<test::AllocationScope>();
    const double t = 0.01 * static_cast<double>(n);
    estimation::StateEstimate e;
    e.stamp(service::stamp_of(n));
    e.vx(0.6 * std::sin(0.4 * t) + 0.2);
    e.omega(0.3 * std::cos(0.9 * t));
    estimation::Reference r;
    r.stamp(service::stamp_of(n));
    r.v_ref(1.2);
    r.omega_ref(-0.4 + 0.1 * std::sin(t));
    r.goal_reached(n >= kGoalAt);
    ASSERT_TRUE(est_w.write(e));
    ASSERT_TRUE(ref_w.write(r));
    pass(app, h);
    double a = reference.step(brains::normalize_state(e.vx(), e.omega(), r.v_ref() - e.vx(), r.omega_ref() - e.omega()),
                              0.0, false);
    if (r.goal_reached()) a = 0.0;
    const double want = std::clamp(filter.filter_channel(kWheel - 1, a), -1.0, 1.0);
    control::WheelCommand got;
    ASSERT_TRUE(cmd_r.take(got)) << "no command for step " << n;
    ASSERT_EQ(got.stamp().step(), n);
    ASSERT_EQ(got.wheel(), kWheel);
    ASSERT_EQ(got.controller_id(), 1u) << "step " << n;
    ASSERT_EQ(got.torque(), want) << "step " << n;
    EXPECT_FALSE(cmd_r.take(got)) << "a second command for step " << n;
    if (std::abs(want) > 1e-3) ++nonzero;
  }
  EXPECT_GT(nonzero, 300);  // it drove: the comparison is not of zeros
  EXPECT_EQ(measured->allocations(), 0u) << "allocations in the passes from step " << kWarm;
}

// marc-planner's options live in the library (its main is options -> Planner -> run()): the
// defaults hold, values land in their fields, and what is out of range or not a choice is
// refused by CLI11 (the process then exits 2 with the message).
TEST(Apps, ThePlannersOptionsKeepTheirDefaultsAndRefuseWhatIsOutOfRange) {
  const auto parse = [](std::vector<std::string> args, apps::PlannerArgs& a) {
    CLI::App app;
    apps::add_planner_options(app, a);
    args.insert(args.begin(), "marc-planner");
    std::vector<const char*> argv;
    for (const auto& x : args) argv.push_back(x.c_str());
    app.parse(static_cast<int>(argv.size()), argv.data());
  };
  apps::PlannerArgs d;
  parse({}, d);
  EXPECT_EQ(d.memory, "marc-planner.db");
  EXPECT_EQ(d.retry_ms, 300);
  EXPECT_EQ(d.loss_hold_ms, 250);
  EXPECT_EQ(d.resume, "auto");
  apps::PlannerArgs a;
  parse({"--memory", "m.db", "--peer", "planner.standby", "--strength", "50", "--resume", "never", "--xi-v", "0.06"},
        a);
  EXPECT_EQ(a.memory, "m.db");
  EXPECT_EQ(a.peer, "planner.standby");
  EXPECT_EQ(a.strength, 50);
  EXPECT_EQ(a.resume, "never");
  EXPECT_EQ(a.xi_v, 0.06);
  for (const std::vector<std::string>& bad : std::vector<std::vector<std::string>>{
           {"--retries", "0"}, {"--retry-ms", "5"}, {"--resume", "sometimes"}, {"--learn-budget", "-1"}}) {
    apps::PlannerArgs b;
    EXPECT_THROW(parse(bad, b), CLI::ParseError) << bad[0] << " " << bad[1];
  }
}

// A Navigator App with the goal (35, 35) on domain `domain`, the test as its estimator.
struct NavigatorRig {
  static mission::Goal goal() {
    mission::Goal g;
    g.id(1);
    g.x(35.0);
    g.y(35.0);
    g.tolerance(0.25);
    return g;
  }
  explicit NavigatorRig(int domain)
      : h(domain, "navigator", common::Role::ROLE_NAVIGATOR),
        app(h.ctx, goal(), brains::OnlineLearningParams{}, ""),
        est_p(bus::make_participant({bus::Vendor::kMemory, domain, "estimator"}, qos())),
        est_w(service::make_writer(*est_p, topics::kEstimate, service::ClockMode::kRealtime)),
        ref_r(*est_p, std::string(topics::kReference.name),
              service::topic_qos(est_p->qos(), topics::kReference.name, service::ClockMode::kRealtime)) {}
  Host h;
  apps::Navigator app;
  std::unique_ptr<bus::Participant> est_p;
  bus::Writer<estimation::StateEstimate> est_w;
  bus::Reader<estimation::Reference> ref_r;
};

// An estimate stamped far in the future is refused (StepGuard): the navigator answers the real
// steps on (before, the forged step was answered and every later real one taken for a re-send).
TEST(Apps, TheNavigatorRefusesAnEstimateFarInTheFutureAndAnswersTheRealStepsOn) {
  NavigatorRig rig(17);
  auto& [h, app, est_p, est_w, ref_r] = rig;
  auto estimate = [](std::uint64_t n) {
    estimation::StateEstimate e;
    e.stamp(service::stamp_of(n));
    e.x(0.01 * static_cast<double>(n % 1000));
    e.y(0.01 * static_cast<double>(n % 1000));
    e.theta(0.785);
    e.vx(1.0);
    return e;
  };
  estimation::Reference r;
  for (std::uint64_t n = 0; n <= 80; ++n) {
    if (n == 40) {
      ASSERT_TRUE(est_w.write(estimate(100'000'001)));
      pass(app, h);
      EXPECT_FALSE(ref_r.take(r)) << "a reference for the forged step";
    }
    ASSERT_TRUE(est_w.write(estimate(n)));
    pass(app, h);
    ASSERT_TRUE(ref_r.take(r)) << "no reference for step " << n;
    ASSERT_EQ(r.stamp().step(), n);
  }
  EXPECT_EQ(h.status.current().rejected_samples(), 1u);
}

TEST(Apps, TheNavigatorAppsPassAllocatesNothingWhileItTracksAGoal) {
  NavigatorRig rig(14);
  auto& [h, app, est_p, est_w, ref_r] = rig;
  std::unique_ptr<test::AllocationScope> measured;
  estimation::Reference r;
  for (std::uint64_t n = 0; n <= kWarm + 200; ++n) {
    if (n == kWarm) measured = std::make_unique<test::AllocationScope>();
    estimation::StateEstimate e;  // the rover creeping along the diagonal
    e.stamp(service::stamp_of(n));
    e.x(0.01 * static_cast<double>(n));
    e.y(0.01 * static_cast<double>(n));
    e.theta(0.785);
    e.vx(1.0);
    ASSERT_TRUE(est_w.write(e));
    pass(app, h);
    ASSERT_TRUE(ref_r.take(r)) << "no reference for step " << n;
    ASSERT_EQ(r.stamp().step(), n);
  }
  EXPECT_GT(r.v_ref(), 0.1);  // it is driving toward the goal
  EXPECT_FALSE(r.goal_reached());
  EXPECT_EQ(measured->allocations(), 0u) << "allocations in 201 passes (estimate write, pass, take)";
}

// A realtime plant takes only the current step's command (issue 23 §3): a resumed agent's
// backlog (commands for steps long past, arriving at once) and a command for a step far in the
// future are refused and counted, and neither changes what drives the wheels. Wheel 1 has a
// live agent (the test, answering every tick with 0.4); wheel 2 only the backlog (0.9); at step
// 50 a command for step 50 + 500 (-0.9) tries to make wheel 1's real commands look old.
TEST(Apps, ARealtimePlantRefusesABacklogOfOldCommandsAndOneForAFutureStepAndCountsThem) {
  constexpr int kDomain = 14;
  Host plant_h(kDomain, "plant", common::Role::ROLE_PLANT);
  apps::PlantArgs pa;
  pa.max_steps = 90;
  apps::Plant plant_app(plant_h.ctx, pa);
  // fbl: one participant that may command every wheel (bus::may_command_wheel).
  auto agent_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "fbl"}, qos());
  const auto rt = service::ClockMode::kRealtime;
  bus::Waker waker;
  bus::Reader<sensors::PlantTick> tick_r(*agent_p, std::string(topics::kTick.name),
                                         service::topic_qos(agent_p->qos(), topics::kTick.name, rt), {&waker, {}});
  bus::Reader<agents::AgentStatus> status_r(*agent_p, std::string(topics::kAgentStatus.name), {&waker, {}});
  auto cmd_w = service::make_writer(*agent_p, topics::kWheelCommand, rt);
  const auto command = [](std::uint8_t wheel, std::uint64_t step, double u) {
    control::WheelCommand c;
    c.wheel(wheel);
    c.stamp(service::stamp_of(step));
    c.torque(u);
    c.agent_id("control.test");
    return c;
  };
  std::thread plant_t([&] { EXPECT_EQ(plant_app.run(), 0); });
  std::vector<sensors::PlantTick> ticks;
  bool backlog_sent = false, future_sent = false;
  std::uint64_t backlog_next = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < until) {
    sensors::PlantTick t;
    bool fresh = false;
    while (tick_r.take(t)) {
      ticks.push_back(t);
      fresh = true;
    }
    if (!ticks.empty() && ticks.back().stamp().step() >= pa.max_steps) break;
    if (fresh) {
      const auto n = ticks.back().stamp().step();
      ASSERT_TRUE(cmd_w.write(command(1, n, 0.4)));
      // Four at a time (the reader keeps the last 4 of a wheel, as over DDS): steps 0..19.
      if (n >= 30 && backlog_next < 20) {
        for (int j = 0; j < 4; ++j, ++backlog_next) ASSERT_TRUE(cmd_w.write(command(2, backlog_next, 0.9)));
        backlog_sent = backlog_next == 20;
      }
      if (n >= 50 && !future_sent) {
        ASSERT_TRUE(cmd_w.write(command(1, n + 500, -0.9)));
        future_sent = true;
      }
    }
    waker.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
  }
  plant_t.join();
  ASSERT_TRUE(backlog_sent && future_sent);
  int driven_after_future = 0;
  for (const auto& t : ticks) {
    EXPECT_NE(t.command()[1], 0.9) << "the backlog drove wheel 2 at step " << t.stamp().step();
    EXPECT_NE(t.command()[0], -0.9) << "the future command drove wheel 1 at step " << t.stamp().step();
    if (t.stamp().step() > 55 && t.command()[0] == 0.4) ++driven_after_future;
  }
  // Wheel 1 is still driven by its live commands after the forged step (not stalled), though
  // the watchdog may zero a step now and then (the test answers at 20 ms at worst here).
  EXPECT_GT(driven_after_future, 10);
  // Every refused command is counted with the plant's other rejections (its AgentStatus).
  std::uint32_t rejected = 0;
  agents::AgentStatus st;
  while (status_r.take(st)) {
    if (std::string(st.agent_id()) == "plant") rejected = std::max(rejected, st.rejected_samples());
  }
  EXPECT_EQ(rejected, 20u + 1u);  // the backlog (every one older than 3 steps) and the future one
}

// A realtime plant asked to stop (SIGTERM; the supervisor's death reaches it so) brings the
// rover to rest with zero torque before it ends, publishing every step (issue 23 §4: it exited
// with the rover at 2.45 m/s). The test drives all four wheels at 0.8 for 150 steps, then stops it.
TEST(Apps, ARealtimePlantAskedToStopBringsTheRoverToRestFirst) {
  constexpr int kDomain = 15;
  Host plant_h(kDomain, "plant", common::Role::ROLE_PLANT);
  apps::Plant plant_app(plant_h.ctx, apps::PlantArgs{});
  // fbl: one participant that may command every wheel (bus::may_command_wheel).
  auto agent_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "fbl"}, qos());
  const auto rt = service::ClockMode::kRealtime;
  bus::Waker waker;
  bus::Reader<sensors::PlantTick> tick_r(*agent_p, std::string(topics::kTick.name),
                                         service::topic_qos(agent_p->qos(), topics::kTick.name, rt), {&waker, {}});
  bus::Reader<sensors::GroundTruth> truth_r(*agent_p, std::string(topics::kGroundTruth.name),
                                            service::topic_qos(agent_p->qos(), topics::kGroundTruth.name, rt),
                                            {&waker, {}});
  auto cmd_w = service::make_writer(*agent_p, topics::kWheelCommand, rt);
  std::thread plant_t([&] { EXPECT_EQ(plant_app.run(), 0); });
  std::uint64_t n = 0, stopped_at = 0;
  double speed_at_stop = 0.0;
  sensors::GroundTruth last{};
  sensors::PlantTick last_tick{};
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool done = false;
  while (!done && std::chrono::steady_clock::now() < until) {
    waker.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
    sensors::PlantTick t;
    while (tick_r.take(t)) {
      last_tick = t;
      n = t.stamp().step();
      if (stopped_at) continue;
      for (std::uint8_t w = 1; w <= 4; ++w) {
        control::WheelCommand c;
        c.wheel(w);
        c.stamp(service::stamp_of(n));
        c.torque(0.8);
        c.agent_id("control.test");
        ASSERT_TRUE(cmd_w.write(c));
      }
    }
    sensors::GroundTruth g;
    while (truth_r.take(g)) last = g;
    if (!stopped_at && n >= 150) {
      stopped_at = n;
      speed_at_stop = last.vx();
      plant_h.request_stop();
    }
    done = stopped_at && plant_h.stop && last_tick.stamp().step() > stopped_at + 50 && std::abs(last.vx()) < 0.01;
  }
  plant_t.join();
  while (tick_r.take(last_tick)) {
  }
  sensors::GroundTruth g;
  while (truth_r.take(g)) last = g;
  EXPECT_GT(speed_at_stop, 1.0) << "the rover was not moving when asked to stop";
  EXPECT_LT(std::abs(last.vx()), 0.01) << "left rolling at step " << last.stamp().step();
  EXPECT_LT(std::abs(last.omega()), 0.01);
  EXPECT_GT(last.stamp().step(), stopped_at + 50);  // it took steps after the stop (~133 from 2.4 m/s)
  EXPECT_LT(last.stamp().step(), stopped_at + 500);
  for (int w = 0; w < 4; ++w) EXPECT_EQ(last_tick.command()[w], 0.0);
}

// The fbl-lockstep system's four hosts (plant, estimator, navigator, Fbl) on one memory domain,
// lockstep, and its run: the estimator, navigator and Fbl Apps each on its own thread until the
// plant App ends by itself after its steps; returns the plant's exit code.
struct FblLockstepRig {
  FblLockstepRig(int domain, std::uint64_t seed)
      : plant_h(domain, "plant", common::Role::ROLE_PLANT, service::ClockMode::kLockstep, seed),
        est_h(domain, "estimator", common::Role::ROLE_ESTIMATOR, service::ClockMode::kLockstep, seed),
        nav_h(domain, "navigator", common::Role::ROLE_NAVIGATOR, service::ClockMode::kLockstep, seed),
        fbl_h(domain, "fbl", common::Role::ROLE_CONTROL, service::ClockMode::kLockstep, seed) {}
  int run(apps::Plant& plant_app, apps::Estimator& est_app, apps::Navigator& nav_app, apps::Fbl& fbl_app) {
    std::thread est_t([&] { EXPECT_EQ(est_app.run(), 0); });
    std::thread nav_t([&] { EXPECT_EQ(nav_app.run(), 0); });
    std::thread fbl_t([&] { EXPECT_EQ(fbl_app.run(), 0); });
    const int plant_rc = plant_app.run();
    for (Host* h : {&est_h, &nav_h, &fbl_h}) h->request_stop();
    est_t.join();
    nav_t.join();
    fbl_t.join();
    return plant_rc;
  }
  Host plant_h, est_h, nav_h, fbl_h;
};

// The fbl-lockstep system — plant, estimator, navigator, Fbl — as four Apps in this process,
// each on its own thread, on the memory bus: the lockstep run equals plant::Simulation bit for
// bit, as the same four processes over Fast DDS, Cyclone DDS and mixed do
// (LockstepMix.EqualsTheInProcessSimulationBitForBit), in a fraction of the time.
TEST(Apps, TheFblLockstepSystemAsFourAppsInOneProcessEqualsTheSimulationBitForBit) {
  constexpr int kDomain = 13;
  constexpr std::uint64_t kSteps = 600, kSeed = 7;
  const auto lockstep = service::ClockMode::kLockstep;
  FblLockstepRig rig(kDomain, kSeed);
  auto watch_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "test"}, qos());
  bus::Reader<sensors::GroundTruth> truth_r(*watch_p, std::string(topics::kGroundTruth.name),
                                            service::topic_qos(watch_p->qos(), topics::kGroundTruth.name, lockstep));
  apps::PlantArgs pa;
  pa.max_steps = kSteps;
  apps::Plant plant_app(rig.plant_h.ctx, pa);
  apps::Estimator est_app(rig.est_h.ctx);
  mission::Goal goal;
  goal.id(1);
  goal.x(35.0);
  goal.y(35.0);
  goal.tolerance(0.25);
  apps::Navigator nav_app(rig.nav_h.ctx, goal, brains::OnlineLearningParams{}, "");
  apps::Fbl fbl_app(rig.fbl_h.ctx);

  const auto start = std::chrono::steady_clock::now();
  const int plant_rc = rig.run(plant_app, est_app, nav_app, fbl_app);  // ends by itself after kSteps
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(plant_rc, 0);

  std::optional<sensors::GroundTruth> last;
  sensors::GroundTruth t;
  while (truth_r.take(t)) last = t;
  ASSERT_TRUE(last.has_value()) << "no ground truth reached the test's reader";
  EXPECT_EQ(last->stamp().step(), kSteps);

  plant::SimulationConfig cfg;
  cfg.seed = kSeed;
  plant::Simulation sim(cfg);
  for (std::uint64_t k = 0; k < kSteps; ++k) sim.step(sim.filter_action(sim.fbl_action()));
  const auto& x = sim.output().truth;
  EXPECT_EQ(last->x(), x[plant::kX]);
  EXPECT_EQ(last->y(), x[plant::kY]);
  EXPECT_EQ(last->theta(), x[plant::kTheta]);
  EXPECT_EQ(last->vx(), x[plant::kVx]);
  EXPECT_EQ(last->omega(), x[plant::kOmega]);
  EXPECT_GT(x[plant::kX], 1.0);  // the rover moved toward the goal
  std::printf("%llu lockstep steps of four Apps on the memory bus in %.3f s wall (%.0f steps/s)\n",
              static_cast<unsigned long long>(kSteps), wall_s, static_cast<double>(kSteps) / wall_s);
}

// The tracking task (issue 18) on the same four Apps: the Navigator App with a track follows the
// trajectory's COM reference with the navigator's law from step 0, ignores a goal sent while it
// tracks, ends the task at its duration (goal_reached, references 0) — and the run equals the
// same loop written in-process on plant::Simulation (what train's tracking task runs) bit for
// bit, so the over-DDS tracking scenario measures what the in-process sweeps measured.
TEST(Apps, TheNavigatorOnATrackDrivesTheFblLockstepSystemAsTheInProcessTrackingLoopBitForBit) {
  constexpr int kDomain = 16;
  constexpr std::uint64_t kSteps = 1700, kSeed = 11;
  const plant::TrackTask task = plant::parse_track("figure-eight,duration=15");
  const auto lockstep = service::ClockMode::kLockstep;
  FblLockstepRig rig(kDomain, kSeed);
  auto watch_p = bus::make_participant({bus::Vendor::kMemory, kDomain, "test"}, qos());
  bus::Reader<sensors::GroundTruth> truth_r(*watch_p, std::string(topics::kGroundTruth.name),
                                            service::topic_qos(watch_p->qos(), topics::kGroundTruth.name, lockstep));
  bus::Reader<estimation::Reference> ref_r(*watch_p, std::string(topics::kReference.name),
                                           service::topic_qos(watch_p->qos(), topics::kReference.name, lockstep));
  apps::PlantArgs pa;
  pa.max_steps = kSteps;
  apps::Plant plant_app(rig.plant_h.ctx, pa);
  apps::Estimator est_app(rig.est_h.ctx);
  apps::Navigator nav_app(rig.nav_h.ctx, std::nullopt, brains::OnlineLearningParams{}, "", task);
  apps::Fbl fbl_app(rig.fbl_h.ctx);
  {
    // A goal while the navigator tracks: logged and ignored (the run below would differ).
    auto op = bus::make_participant({bus::Vendor::kMemory, kDomain, "operator"}, qos());
    bus::Writer<mission::Goal> gw(*op, std::string(topics::kGoal.name));
    mission::Goal g;
    g.id(7);
    g.x(-20.0);
    g.y(30.0);
    g.tolerance(0.25);
    ASSERT_TRUE(gw.write(g));
  }
  const int plant_rc = rig.run(plant_app, est_app, nav_app, fbl_app);
  ASSERT_EQ(plant_rc, 0);
  std::optional<sensors::GroundTruth> last;
  sensors::GroundTruth t;
  while (truth_r.take(t)) last = t;
  ASSERT_TRUE(last.has_value());
  ASSERT_EQ(last->stamp().step(), kSteps);
  std::vector<estimation::Reference> refs;
  for (estimation::Reference r; ref_r.take(r);) refs.push_back(r);
  ASSERT_FALSE(refs.empty());

  // The same loop in-process: the navigator's law toward the COM reference on the estimate.
  plant::SimulationConfig cfg;
  cfg.seed = kSeed;
  plant::Simulation sim(cfg);
  const plant::Trajectory tr(task.trajectory);
  const double x_icr = cfg.rover.x_icr;
  std::optional<std::uint64_t> first_done;
  int checked = 0;
  for (std::uint64_t k = 0; k < kSteps; ++k) {
    const plant::StepOutput& now = sim.output();
    const plant::TrajectoryPoint c = plant::com_reference(tr.at(now.time), x_icr);
    std::array<double, 2> vw = plant::navigator_law(cfg.navigator, now.estimate[plant::kX], now.estimate[plant::kY],
                                                    now.estimate[plant::kTheta], c.x, c.y);
    if (now.time >= task.duration - 1e-9) {
      vw = {0.0, 0.0};
      if (!first_done) first_done = k;
    }
    (void)sim.hold_velocity(vw[0], vw[1]);
    for (const auto& r : refs) {  // the navigator's reference of this step, where the reader kept it
      if (r.stamp().step() != k) continue;
      EXPECT_EQ(r.x_ref(), c.x) << "step " << k;
      EXPECT_EQ(r.y_ref(), c.y) << "step " << k;
      EXPECT_EQ(r.v_ref(), vw[0]) << "step " << k;
      EXPECT_EQ(r.omega_ref(), vw[1]) << "step " << k;
      EXPECT_EQ(r.goal_reached(), now.time >= task.duration - 1e-9) << "step " << k;
      ++checked;
      break;
    }
    sim.step(sim.filter_action(sim.fbl_action()));
  }
  EXPECT_GT(checked, 0) << "no reference of the run was compared";
  ASSERT_TRUE(first_done.has_value());
  EXPECT_EQ(*first_done, 1500u);  // 15 s
  const auto& x = sim.output().truth;
  EXPECT_EQ(last->x(), x[plant::kX]);
  EXPECT_EQ(last->y(), x[plant::kY]);
  EXPECT_EQ(last->theta(), x[plant::kTheta]);
  EXPECT_EQ(last->vx(), x[plant::kVx]);
  // It followed the eight (not the goal at (-20, 30)): within 2 m of the COM reference at 15 s.
  const plant::TrajectoryPoint c15 = plant::com_reference(tr.at(15.0), x_icr);
  EXPECT_LT(std::hypot(x[plant::kX] - c15.x, x[plant::kY] - c15.y), 2.0);
  std::printf("track on four Apps: %d references compared, final truth (%.3f, %.3f) m\n", checked, x[plant::kX],
              x[plant::kY]);
}

// ---- monitor ----------------------------------------------------------------------------------
// The monitor's window inputs (tick, estimate, reference) outlive it (issue 23 §7): the writers
// keep the last 64 steps (stream_kept) and the monitor's readers ask for them. A monitor
// restarted mid-window gets the steps of its outage and analyses that window; under loss its
// readers are reliable and every window is whole.
struct MonitorFeed {
  explicit MonitorFeed(int domain)
      : p(bus::make_participant({bus::Vendor::kMemory, domain, "system"}, qos())),
        tick_w(service::make_writer(*p, topics::kTick, service::ClockMode::kRealtime)),
        est_w(service::make_writer(*p, topics::kEstimate, service::ClockMode::kRealtime)),
        ref_w(service::make_writer(*p, topics::kReference, service::ClockMode::kRealtime)),
        fv_r(*p, std::string(topics::kFaultVector.name)) {}
  // Step n of a rover driving straight at about 1 m/s, the estimate close to the reference.
  // est / ref false: the estimator / navigator skipped the step (it never wrote it).
  void step(std::uint64_t n, bool est = true, bool ref = true) {
    sensors::PlantTick k = tick(n, {0.3, 0.3, 0.3, 0.3});
    k.run_id(run);
    ASSERT_TRUE(tick_w.write(k));
    if (est) write_estimate(n);
    if (ref) write_reference(n);
  }
  void write_estimate(std::uint64_t n) {
    estimation::StateEstimate e;
    e.stamp(service::stamp_of(n));
    e.x(0.01 * static_cast<double>(n));
    e.vx(1.0 + 0.01 * std::sin(0.3 * static_cast<double>(n)));
    e.omega(0.01 * std::cos(0.2 * static_cast<double>(n)));
    e.sensors_in_use(0x3f);
    ASSERT_TRUE(est_w.write(e));
  }
  void write_reference(std::uint64_t n) {
    estimation::Reference r;
    r.stamp(service::stamp_of(n));
    r.v_ref(1.0);
    r.goal_id(1);
    ASSERT_TRUE(ref_w.write(r));
  }
  // The windows of the fault vectors published since the last call.
  std::vector<std::uint32_t> windows() {
    std::vector<std::uint32_t> w;
    monitor::FaultVector f;
    while (fv_r.take(f)) w.push_back(f.window());
    return w;
  }
  std::uint32_t run = 7;  // the plant's run id
  std::unique_ptr<bus::Participant> p;
  bus::Writer<sensors::PlantTick> tick_w;
  bus::Writer<estimation::StateEstimate> est_w;
  bus::Writer<estimation::Reference> ref_w;
  bus::Reader<monitor::FaultVector> fv_r;
};

struct MonitorHost {
  MonitorHost(int domain, const std::string& state)
      : h(domain, "monitor", common::Role::ROLE_MONITOR), app(h.ctx, state, {}) {}
  // Steps from..to, a pass after each; the windows published meanwhile. skip(n) -> {est, ref}.
  std::vector<std::uint32_t> drive(MonitorFeed& feed, std::uint64_t from, std::uint64_t to,
                                   const std::function<std::pair<bool, bool>(std::uint64_t)>& skip = {}) {
    std::vector<std::uint32_t> got;
    for (std::uint64_t n = from; n <= to; ++n) {
      const auto [est, ref] = skip ? skip(n) : std::pair<bool, bool>{true, true};
      feed.step(n, est, ref);
      pass(app, h);
      for (auto w : feed.windows()) got.push_back(w);
    }
    return got;
  }
  Host h;
  apps::Monitor app;
};

TEST(Apps, AMonitorRestartedMidWindowGetsTheOutagesStepsFromTheWritersAndAnalysesThatWindow) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc-monitor-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string state = (dir / "monitor.state").string();
  MonitorFeed feed(18);
  std::uint64_t n = 1;
  {
    MonitorHost first(18, state);
    for (; n <= 100; ++n) {
      feed.step(n);
      pass(first.app, first.h);
    }
    EXPECT_EQ(feed.windows(), (std::vector<std::uint32_t>{1}));
  }                                    // killed at step 100: window 2 (steps 65..128) is a third gathered
  for (; n <= 110; ++n) feed.step(n);  // 10 steps with no monitor (more than a window may miss)
  MonitorHost second(18, state);
  pass(second.app, second.h);
  // The restored output of window 1 again (its durable sample died with the first), and
  // nothing analysed yet: window 1's steps came again with the history and are not re-learned.
  EXPECT_EQ(feed.windows(), (std::vector<std::uint32_t>{1}));
  for (; n <= 128; ++n) {
    feed.step(n);
    pass(second.app, second.h);
  }
  // Window 2 whole: 36 steps the first saw, 10 of the outage, 18 after, the 46 before the
  // restart from the writers' history. (Before stream_kept: not analysed, 46 steps missing;
  // the first window after the restart was 3, at step 192.)
  EXPECT_EQ(feed.windows(), (std::vector<std::uint32_t>{2}));
  EXPECT_EQ(brains::Monitor::load(state).last_published->window_index, 2u);
  EXPECT_EQ(second.h.status.current().stamp().step(), 128u);
  std::filesystem::remove_all(dir);
}

// The state file of an earlier launch (another plant run) restores the networks, not the place:
// the new run's windows are analysed from its first step.
TEST(Apps, AMonitorStartedOnTheStateFileOfAnEarlierRunAnalysesTheNewRunFromItsStart) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc-monitor-run-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string state = (dir / "monitor.state").string();
  {
    MonitorFeed feed(20);
    MonitorHost first(20, state);
    EXPECT_EQ(first.drive(feed, 1, 200), (std::vector<std::uint32_t>{1, 2, 3}));
  }
  ASSERT_EQ(brains::Monitor::load(state).last_run, 7u);
  MonitorFeed feed(21);
  feed.run = 8;
  MonitorHost second(21, state);
  // Window 3 re-published at the start (the restored output), then the new run's 1 and 2.
  EXPECT_EQ(feed.windows(), (std::vector<std::uint32_t>{3}));
  EXPECT_EQ(second.drive(feed, 1, 128), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(brains::Monitor::load(state).last_run, 8u);
  std::filesystem::remove_all(dir);
}

// Under loss between hosts the estimator skips the steps whose tick it lost and the navigator
// those whose estimate it lost (~20 % and ~36 % at 20 % loss): those steps never come on the
// monitor's reliable streams, and their windows had more than 6 steps missing. A step whose
// tick came takes the step before's estimate / reference (as the controllers do) once a later
// one shows it was not written; a stage gone longer than 16 steps is not made up.
TEST(Apps, StepsAStageSkippedAreAnalysedWithTheStepBeforesAndAStageGoneLongerIsNot) {
  MonitorFeed feed(22);
  MonitorHost m(22, "");
  const auto skipped = [](std::uint64_t n) { return std::pair<bool, bool>{n % 5 != 0, n % 3 != 1}; };
  // Window 5 ends at step 320, whose estimate was skipped: held once a later one comes.
  EXPECT_EQ(m.drive(feed, 1, 320, skipped), (std::vector<std::uint32_t>{1, 2, 3, 4}));
  // Steps 321..360 without an estimate (the estimator restarting): 320 and 16 more held, 24
  // missing (window 6 not analysed), then whole steps again.
  const auto gone = [](std::uint64_t n) { return std::pair<bool, bool>{n > 360, true}; };
  EXPECT_EQ(m.drive(feed, 321, 640, gone), (std::vector<std::uint32_t>{5, 7, 8, 9, 10}));
}

TEST(Apps, UnderLossOfAFifthOfTheStreamsTheMonitorsReadersStillGetEveryStepAndAnalyseEveryWindow) {
  MonitorFeed feed(19);
  MonitorHost m(19, "");
  // What the plain (best-effort) readers of the same streams get under the same loss.
  bus::Reader<estimation::StateEstimate> plain(*feed.p, std::string(topics::kEstimate.name));
  for (const auto& t : {topics::kTick.name, topics::kEstimate.name, topics::kReference.name}) {
    bus::memory::set_loss(19, std::string(t), 0.2);
  }
  std::size_t plain_got = 0;
  std::vector<std::uint32_t> got;
  for (std::uint64_t n = 1; n <= 640; ++n) {
    feed.step(n);
    pass(m.app, m.h);
    estimation::StateEstimate e;
    while (plain.take(e)) ++plain_got;
    for (auto w : feed.windows()) got.push_back(w);
  }
  for (const auto& t : {topics::kTick.name, topics::kEstimate.name, topics::kReference.name}) {
    bus::memory::set_loss(19, std::string(t), 0.0);
  }
  EXPECT_LT(plain_got, 560u) << "the loss did not apply: the test shows nothing";
  EXPECT_GT(plain_got, 440u);
  EXPECT_EQ(got, (std::vector<std::uint32_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
}

}  // namespace

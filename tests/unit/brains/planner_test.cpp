#include "marc/brains/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

namespace marc::brains {
namespace {

using K = ActionKind;

std::vector<K> kinds(const std::vector<Action>& a) {
  std::vector<K> k;
  for (const auto& x : a) {
    EXPECT_FALSE(x.reason.empty()) << to_string(x.kind);
    k.push_back(x.kind);
  }
  return k;
}

FaultVectorEvent fv(FaultSignature f) { return {f, 0}; }

Controller learned(const std::string& id) {
  Controller c;
  c.id = id;
  c.weights.assign(100, 0.0);
  return c;
}

PlannerState running_with_default() {
  PlannerState s;
  s.solutions = {{"c0", {1, 1, 1, 1, 1, 1, 1}}};
  s.mode = PlannerMode::kRunning;
  s.active_controller = "c0";
  return s;
}

// Table: (name, state, event, expected action kinds, expected next mode)
struct Row {
  std::string name;
  PlannerState state;
  PlannerEvent event;
  std::vector<K> actions;
  PlannerMode mode;
};

class PlannerTable : public ::testing::TestWithParam<Row> {};

TEST_P(PlannerTable, Rule) {
  const Row& r = GetParam();
  const Decision d = decide(r.state, r.event);
  EXPECT_EQ(kinds(d.actions), r.actions) << d.reason;
  EXPECT_EQ(d.next.mode, r.mode) << d.reason;
  EXPECT_FALSE(d.reason.empty());
}

PlannerState learning_state() {
  PlannerState s = running_with_default();
  s.mode = PlannerMode::kLearning;
  s.current_faults = {1, 1, 1, 1, 1, 1, 2};
  return s;
}

PlannerState learning_with_retry() {
  PlannerState s = learning_state();
  s.max_learning_attempts = 2;
  return s;
}

PlannerState shutdown_state() {
  PlannerState s = running_with_default();
  s.mode = PlannerMode::kShutdown;
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    Modes, PlannerTable,
    ::testing::Values(
        Row{"start_default",
            [] {
              auto s = running_with_default();
              s.mode = PlannerMode::kIdle;
              return s;
            }(),
            StartTask{},
            {K::kSendController, K::kEnableMonitor, K::kTaskEnable},
            PlannerMode::kRunning},
        Row{"start_empty_memory_learns_first",
            PlannerState{},
            StartTask{},
            {K::kDisableMonitor, K::kSendController, K::kStartLearning},
            PlannerMode::kLearning},
        Row{"default_keeps_strategy", running_with_default(), fv({1, 1, 1, 1, 1, 1, 1}), {}, PlannerMode::kRunning},
        Row{"sensor_fault_excludes_and_resumes",
            running_with_default(),
            fv({2, 1, 1, 1, 1, 1, 1}),
            {K::kTaskDisable, K::kSetSensorR, K::kTaskEnable},
            PlannerMode::kRunning},
        Row{"gps_and_ins_fault",
            running_with_default(),
            fv({1, 1, 1, 1, 2, 3, 1}),
            {K::kTaskDisable, K::kSetSensorR, K::kSetSensorR, K::kTaskEnable},
            PlannerMode::kRunning},
        Row{"full_network_minus_one_is_a_fault",
            running_with_default(),
            fv({1, 1, 1, -1, 1, 1, 1}),
            {K::kTaskDisable, K::kSetSensorR, K::kTaskEnable},
            PlannerMode::kRunning},
        Row{"unmodelled_fault_orders_learning",
            running_with_default(),
            fv({1, 1, 1, 1, 1, 1, 2}),
            {K::kTaskDisable, K::kDisableMonitor, K::kSendController, K::kStartLearning},
            PlannerMode::kLearning},
        Row{"learned_stores_and_resumes",
            learning_state(),
            LearningResult{true, learned("c1"), "converged"},
            {K::kStoreController, K::kSendController, K::kEnableMonitor, K::kTaskEnable},
            PlannerMode::kRunning},
        Row{"unlearnable_shuts_down",
            learning_state(),
            LearningResult{false, {}, "limit"},
            {K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator},
            PlannerMode::kShutdown},
        Row{"failed_learning_retries_from_scratch",
            learning_with_retry(),
            LearningResult{false, {}, "limit"},
            {K::kSendController, K::kStartLearning},
            PlannerMode::kLearning},
        Row{"faults_ignored_while_learning", learning_state(), fv({2, 2, 1, 1, 1, 1, 2}), {}, PlannerMode::kLearning},
        Row{"agent_failure_shuts_down",
            learning_state(),
            AgentStatusEvent{2, AgentStatus::kFailed},
            {K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator},
            PlannerMode::kShutdown},
        Row{"shutdown_ignores_start", shutdown_state(), StartTask{}, {}, PlannerMode::kShutdown},
        Row{"operator_reset_leaves_shutdown", shutdown_state(), OperatorReset{}, {}, PlannerMode::kIdle}),
    [](const auto& param_info) { return param_info.param.name; });

TEST(Planner, SensorExclusionIsLatched) {
  Planner p(running_with_default());
  auto a = p.handle(fv({2, 1, 1, 1, 1, 1, 1}));
  ASSERT_EQ(kinds(a), (std::vector<K>{K::kTaskDisable, K::kSetSensorR, K::kTaskEnable}));
  EXPECT_EQ(a[1].module, 0);
  EXPECT_EQ(a[1].value, ResourceMemory::kExcludedR);
  EXPECT_TRUE(p.state().resources.excluded[0]);
  // The dead encoder now reads a constant; the monitor's vector returns to all 1.
  a = p.handle(fv({1, 1, 1, 1, 1, 1, 1}));
  EXPECT_TRUE(a.empty()) << p.last_reason();
  EXPECT_TRUE(p.state().resources.excluded[0]);
  EXPECT_EQ(p.state().resources.r[0], ResourceMemory::kExcludedR);
  // a repeated alarm on the latched sensor does not stop the task again
  a = p.handle(fv({3, 1, 1, 1, 1, 1, 1}));
  EXPECT_TRUE(a.empty()) << p.last_reason();
  // only the operator clears it
  a = p.handle(OperatorReset{});
  ASSERT_EQ(kinds(a), (std::vector<K>{K::kSetSensorR, K::kTaskDisable}));
  EXPECT_EQ(a[0].value, 2.0);
  EXPECT_FALSE(p.state().resources.excluded[0]);
  EXPECT_EQ(p.state().resources.r[0], 2.0);
}

TEST(Planner, ClosestControllerBySignature) {
  std::vector<ControllerSummary> ms = {{"default", {1, 1, 1, 1, 1, 1, 1}},
                                       {"unc2", {1, 1, 1, 1, 1, 1, 2}},
                                       {"enc1_unc2", {2, 1, 1, 1, 1, 1, 2}},
                                       {"unc2_new", {1, 1, 1, 1, 1, 1, 2}}};
  EXPECT_EQ(closest_controller(ms, {1, 1, 1, 1, 1, 1, 1})->id, "default");
  EXPECT_EQ(closest_controller(ms, {1, 1, 1, 1, 1, 1, 2})->id, "unc2_new");  // tie: most recent
  EXPECT_EQ(closest_controller(ms, {2, 1, 1, 1, 1, 1, 3})->id, "enc1_unc2");
  EXPECT_FALSE(closest_controller({}, {1, 1, 1, 1, 1, 1, 1}).has_value());
}

TEST(Planner, FullScenarioLearnThenFaultThenShutdown) {
  Planner p;
  auto a = p.handle(StartTask{});
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning);
  EXPECT_EQ(a[1].controller_id, "");  // from scratch
  a = p.handle(LearningResult{true, learned("c1"), ""});
  EXPECT_EQ(p.state().active_controller, "c1");
  EXPECT_EQ(p.state().solutions.size(), 1u);
  // sensor fault, then unmodelled fault: the latched sensor is part of the signature
  (void)p.handle(fv({1, 1, 1, 1, 2, 1, 1}));
  a = p.handle(fv({1, 1, 1, 1, 1, 1, 2}));
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning);
  EXPECT_EQ(a[2].controller_id, "c1");  // closest stored controller as the starting point
  EXPECT_EQ(p.state().current_faults, (FaultSignature{1, 1, 1, 1, 2, 1, 2}));
  a = p.handle(LearningResult{false, {}, "episode limit"});
  EXPECT_EQ(p.state().mode, PlannerMode::kShutdown);
  EXPECT_EQ(p.handle(StartTask{}).size(), 0u);
  (void)p.handle(OperatorReset{});
  a = p.handle(StartTask{});
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_EQ(p.state().active_controller, "c1");
}

// The relearn guard: a learned controller rejected by f_unc within kRelearnWindows windows did
// not solve the fault; after max_relearns of them in a row the fault is unlearnable.
constexpr FaultSignature kUncOnly{1, 1, 1, 1, 1, 1, 2};
constexpr FaultSignature kQuiet{1, 1, 1, 1, 1, 1, 1};

TEST(PlannerRelearn, ControllersRejectedSoonAfterTheyWentInEndInSafeShutdown) {
  Planner p(running_with_default());  // max_relearns = 2
  (void)p.handle(fv(kUncOnly));       // the fault: first learning order
  ASSERT_EQ(p.state().mode, PlannerMode::kLearning);
  for (int k = 1; k <= 3; ++k) {
    (void)p.handle(LearningResult{true, learned("c" + std::to_string(k)), ""});
    ASSERT_EQ(p.state().mode, PlannerMode::kRunning);
    (void)p.handle(fv(kQuiet));  // one quiet window, then the fault is back
    const auto a = p.handle(fv(kUncOnly));
    if (k < 3) {
      EXPECT_EQ(p.state().mode, PlannerMode::kLearning) << "relearn " << k << ": " << p.last_reason();
      EXPECT_EQ(p.state().relearns, k);
    } else {
      EXPECT_EQ(kinds(a), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));
      EXPECT_EQ(p.state().mode, PlannerMode::kShutdown);
      EXPECT_NE(p.last_reason().find("last 3 learned controllers"), std::string::npos) << p.last_reason();
    }
  }
  // The three controllers stay stored; an operator reset clears the guard.
  EXPECT_EQ(p.state().solutions.size(), 4u);
  (void)p.handle(OperatorReset{});
  EXPECT_EQ(p.state().relearns, 0);
  EXPECT_EQ(p.state().windows_on_learned, -1);
}

TEST(PlannerRelearn, AControllerThatHoldsItsFirstWindowsResetsTheGuard) {
  Planner p(running_with_default());
  (void)p.handle(fv(kUncOnly));
  (void)p.handle(LearningResult{true, learned("c1"), ""});
  (void)p.handle(fv(kUncOnly));  // rejected at once: relearn 1
  ASSERT_EQ(p.state().relearns, 1);
  (void)p.handle(LearningResult{true, learned("c2"), ""});
  for (int w = 0; w < kRelearnWindows; ++w) (void)p.handle(fv(kQuiet));
  EXPECT_EQ(p.state().relearns, 1) << "the guard must watch all of the first windows";
  (void)p.handle(fv(kQuiet));  // c2 held: it solved the fault
  EXPECT_EQ(p.state().relearns, 0);
  EXPECT_EQ(p.state().windows_on_learned, -1);
  // A fault much later is a new one: learning as usual, not a relearn.
  (void)p.handle(fv(kUncOnly));
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning);
  EXPECT_EQ(p.state().relearns, 0);
}

TEST(PlannerRelearn, AnAlarmAfterTheWatchedWindowsIsANewFaultNotARelearn) {
  PlannerState s = running_with_default();
  s.max_relearns = 0;  // the strictest setting: the first rejection already shuts down
  Planner p(s);
  (void)p.handle(fv(kUncOnly));
  (void)p.handle(LearningResult{true, learned("c1"), ""});
  for (int w = 0; w < kRelearnWindows; ++w) (void)p.handle(fv({1, 1, 1, 1, 1, 1, 1}));
  (void)p.handle(fv(kUncOnly));  // window 9 after c1 went in
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning) << p.last_reason();
  (void)p.handle(LearningResult{true, learned("c2"), ""});
  (void)p.handle(fv(kUncOnly));  // window 1 after c2: rejected, and max_relearns is 0
  EXPECT_EQ(p.state().mode, PlannerMode::kShutdown) << p.last_reason();
}

// Solution memory reuse (thesis §4.2, issue 19 item 4): the same unmodelled fault again, while
// another controller runs (the default after a new launch with the same memory, or after an
// operator reset), puts in the controller stored for that signature without learning; if it is
// rejected within the watched windows, the planner learns as for a relearn.
TEST(PlannerReuse, TheSameFaultAgainReusesItsStoredControllerWithoutLearning) {
  PlannerState s = running_with_default();
  s.solutions.push_back({"c-unc", kUncOnly});
  s.solutions.push_back({"c-other", {1, 1, 1, 1, 1, 2, 2}});
  Planner p(s);
  const auto a = p.handle(fv(kUncOnly));
  EXPECT_EQ(kinds(a), (std::vector<K>{K::kTaskDisable, K::kSendController, K::kEnableMonitor, K::kTaskEnable}))
      << p.last_reason();
  EXPECT_EQ(a[1].controller_id, "c-unc");
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_EQ(p.state().active_controller, "c-unc");
  EXPECT_EQ(p.state().current_faults, kUncOnly);
  EXPECT_EQ(p.state().windows_on_learned, 0);
  EXPECT_NE(p.last_reason().find("reuse it without learning"), std::string::npos) << p.last_reason();
  // It holds: the guard resets, nothing is learned.
  for (int w = 0; w <= kRelearnWindows; ++w) EXPECT_TRUE(kinds(p.handle(fv(kQuiet))).empty());
  EXPECT_EQ(p.state().windows_on_learned, -1);
  EXPECT_EQ(p.state().solutions.size(), 3u);
}

TEST(PlannerReuse, AReusedControllerRejectedAtOnceIsRelearnedAndAnotherSignatureIsLearned) {
  PlannerState s = running_with_default();
  s.solutions.push_back({"c-unc", kUncOnly});
  Planner p(s);
  (void)p.handle(fv(kUncOnly));  // reused
  ASSERT_EQ(p.state().active_controller, "c-unc");
  const auto a = p.handle(fv(kUncOnly));  // back within the watched windows: it does not solve it
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning) << p.last_reason();
  EXPECT_EQ(p.state().relearns, 1);
  const std::vector<K> ka = kinds(a);
  EXPECT_NE(std::find(ka.begin(), ka.end(), K::kStartLearning), ka.end());

  // A stored controller of another signature is a starting point, not a reuse.
  PlannerState t = running_with_default();
  t.solutions.push_back({"c-gps", {1, 1, 1, 1, 2, 1, 2}});
  Planner q(t);
  const auto b = q.handle(fv(kUncOnly));
  EXPECT_EQ(q.state().mode, PlannerMode::kLearning) << q.last_reason();
  EXPECT_EQ(b.back().kind, K::kStartLearning);
}

// The mode across a restart: the record of a state and the state a Resume rebuilds from it.
// A planner restarted from the record of any point of a learn-then-run scenario decides as the
// one that was not restarted.
PlannerState fresh_with(const std::vector<ControllerSummary>& solutions) {
  PlannerState s;
  s.solutions = solutions;
  return s;
}

TEST(PlannerResume, RunningComesBackWithItsLearnedControllerNotTheDefault) {
  Planner p(running_with_default());
  (void)p.handle(fv(kUncOnly));
  (void)p.handle(LearningResult{true, learned("c1"), ""});
  (void)p.handle(fv(kQuiet));
  ASSERT_EQ(p.state().active_controller, "c1");
  const ModeRecord rec = mode_record(p.state());
  EXPECT_EQ(rec.mode, PlannerMode::kRunning);
  EXPECT_EQ(rec.windows_on_learned, 1);

  Planner q(fresh_with(p.state().solutions));
  const auto a = q.handle(Resume{rec});
  EXPECT_EQ(kinds(a), (std::vector<K>{K::kSendController, K::kEnableMonitor, K::kTaskEnable}));
  EXPECT_EQ(a[0].controller_id, "c1");
  EXPECT_EQ(q.state().mode, PlannerMode::kRunning);
  EXPECT_EQ(q.state().current_faults, kUncOnly);
  EXPECT_EQ(q.state().windows_on_learned, 1);
  // A StartTask in its place would have gone back to the default controller.
  Planner r(fresh_with(p.state().solutions));
  EXPECT_EQ(r.handle(StartTask{})[0].controller_id, "c0");
  // The relearn guard goes on where it was: c1 rejected in its second window is relearn 1.
  (void)q.handle(fv(kUncOnly));
  (void)p.handle(fv(kUncOnly));
  EXPECT_EQ(q.state().relearns, 1);
  EXPECT_EQ(q.state(), p.state());
}

TEST(PlannerResume, LearningOrdersItsSessionAgainFromTheSameStartingPoint) {
  PlannerState s = running_with_default();
  // Learned for a neighbouring signature: the closest starting point, not a reuse (PlannerReuse).
  s.solutions.push_back({"c5", {1, 1, 1, 1, 1, 2, 2}});
  Planner p(s);
  (void)p.handle(fv(kUncOnly));
  ASSERT_EQ(p.state().mode, PlannerMode::kLearning);
  ModeRecord order;
  order.mode = PlannerMode::kLearning;
  order.order_seq = 77;
  order.order_step = 640;
  order.order_budget = 60.0;
  order.launch = "L";
  const ModeRecord rec = mode_record(p.state(), order);
  EXPECT_EQ(rec.order_seq, 77u);
  EXPECT_EQ(rec.order_step, 640u);
  EXPECT_EQ(rec.launch, "L");
  EXPECT_EQ(rec.active_controller, "c5");  // the closest stored one
  // The order fields hold only while learning.
  EXPECT_EQ(mode_record(running_with_default(), order).order_seq, 0u);

  Planner q(fresh_with(s.solutions));
  const auto a = q.handle(Resume{rec});
  EXPECT_EQ(kinds(a), (std::vector<K>{K::kDisableMonitor, K::kSendController, K::kStartLearning}));
  EXPECT_EQ(a[2].controller_id, "c5");
  EXPECT_EQ(q.state().mode, PlannerMode::kLearning);
  EXPECT_EQ(q.state().current_faults, kUncOnly);
  // The session's result is taken as by the planner that ordered it.
  (void)q.handle(LearningResult{true, learned("c6"), ""});
  (void)p.handle(LearningResult{true, learned("c6"), ""});
  EXPECT_EQ(q.state(), p.state());
  EXPECT_EQ(q.state().solutions.back(), (ControllerSummary{"c6", kUncOnly}));
}

TEST(PlannerResume, ShutdownStaysShutDownAndIdleStaysIdle) {
  ModeRecord rec;
  rec.mode = PlannerMode::kShutdown;
  rec.faults = {1, 1, 1, 1, 1, 1, 2};
  Planner q(fresh_with({{"c0", kQuiet}}));
  auto a = q.handle(Resume{rec});
  EXPECT_EQ(kinds(a), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));
  EXPECT_EQ(q.state().mode, PlannerMode::kShutdown);
  EXPECT_TRUE(q.handle(StartTask{}).empty()) << "a start before the operator reset";
  (void)q.handle(OperatorReset{});
  EXPECT_EQ(q.state().mode, PlannerMode::kIdle);

  rec.mode = PlannerMode::kIdle;
  Planner i(fresh_with({{"c0", kQuiet}}));
  EXPECT_TRUE(i.handle(Resume{rec}).empty());
  EXPECT_EQ(i.state().mode, PlannerMode::kIdle);
  EXPECT_EQ(kinds(i.handle(StartTask{})), (std::vector<K>{K::kSendController, K::kEnableMonitor, K::kTaskEnable}));
}

TEST(PlannerResume, AStoredControllerThatIsGoneIsAStartAndAResumeWhileActiveIsIgnored) {
  ModeRecord rec;
  rec.mode = PlannerMode::kRunning;
  rec.active_controller = "c9";  // not in M_s (deleted by hand)
  Planner q(fresh_with({{"c0", kQuiet}}));
  const auto a = q.handle(Resume{rec});
  ASSERT_EQ(kinds(a), (std::vector<K>{K::kSendController, K::kEnableMonitor, K::kTaskEnable}));
  EXPECT_EQ(a[0].controller_id, "c0");
  EXPECT_NE(q.last_reason().find("'c9' is not in M_s"), std::string::npos) << q.last_reason();
  // Learning from a starting point that is gone: the closest one there is.
  rec.mode = PlannerMode::kLearning;
  Planner l(fresh_with({{"c0", kQuiet}}));
  EXPECT_EQ(l.handle(Resume{rec})[2].controller_id, "c0");
  // Only a planner that has not started takes a resume.
  Planner r(running_with_default());
  EXPECT_TRUE(r.handle(Resume{rec}).empty());
  EXPECT_EQ(r.state(), running_with_default());
}

}  // namespace
}  // namespace marc::brains

namespace marc::brains {
namespace {

TEST(PlannerLiveness, OneLostMotorIsCarriedAndBothOfOneSideShutDown) {
  Planner p(running_with_default());
  using W = LivenessEvent::Who;
  EXPECT_TRUE(p.handle(LivenessEvent{W::kControl, 1, false}).empty());  // FL lost: carry on
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_TRUE(p.state().lost[1]);
  EXPECT_NE(p.last_reason().find("carry on"), std::string::npos) << p.last_reason();
  EXPECT_TRUE(p.handle(LivenessEvent{W::kControl, 2, false}).empty());  // FR too: one per side
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_TRUE(p.handle(LivenessEvent{W::kControl, 1, true}).empty());  // FL back
  EXPECT_FALSE(p.state().lost[1]);
  const auto a = p.handle(LivenessEvent{W::kControl, 3, false});  // FR + RR: right side gone
  EXPECT_EQ(kinds(a), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));
  EXPECT_EQ(p.state().mode, PlannerMode::kShutdown);
  EXPECT_NE(p.last_reason().find("right side"), std::string::npos) << p.last_reason();
}

TEST(PlannerLiveness, ALostMonitorMeansNoFaultDetectionUntilItIsBack) {
  Planner p(running_with_default());
  using W = LivenessEvent::Who;
  EXPECT_TRUE(p.handle(LivenessEvent{W::kMonitor, 0, false}).empty());
  EXPECT_FALSE(p.state().fdd_available);
  EXPECT_NE(p.last_reason().find("without fault detection"), std::string::npos) << p.last_reason();
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_TRUE(p.handle(LivenessEvent{W::kMonitor, 0, true}).empty());
  EXPECT_TRUE(p.state().fdd_available);
  EXPECT_TRUE(p.handle(LivenessEvent{W::kControl, 7, false}).empty());  // bad index: ignored
  EXPECT_NE(p.last_reason().find("bad agent index"), std::string::npos);
}

}  // namespace
}  // namespace marc::brains

namespace marc::brains {
namespace {

TEST(PlannerLiveness, AlarmsOfWindowsAroundAnAgentOutageAreExplainedNotActedOn) {
  Planner p(running_with_default());
  using W = LivenessEvent::Who;
  (void)p.handle(LivenessEvent{W::kOther, 0, false, 1000, "navigator"});
  (void)p.handle(LivenessEvent{W::kOther, 0, true, 1010, "navigator"});
  EXPECT_EQ(p.state().outage_from, 968u);
  EXPECT_EQ(p.state().outage_to, 1138u);
  const FaultSignature unc{1, 1, 1, 1, 1, 1, 2};
  // The window of steps 1057..1120 overlaps: explained.
  EXPECT_TRUE(p.handle(FaultVectorEvent{unc, 16, 1120}).empty());
  EXPECT_NE(p.last_reason().find("explained by the agent outage"), std::string::npos) << p.last_reason();
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  // The window 1202..1265 does not: a persisting alarm is acted on.
  const auto a = p.handle(FaultVectorEvent{unc, 18, 1265});
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.front().kind, K::kTaskDisable);
  EXPECT_EQ(p.state().mode, PlannerMode::kLearning);
}

}  // namespace
}  // namespace marc::brains

// ---- the hold on a loss that would shut the rover down -----------------------------------
namespace marc::brains {
namespace {

using W = LivenessEvent::Who;
using namespace std::chrono_literals;

// A planner that was starved sees every lease expire at once: FR and then RR lost, RR back
// 120 ms later. With the hold the rules never see the right side gone; without it they shut down.
TEST(PlannerLossHold, APartnerBackWithinTheHoldIsNoShutdown) {
  const auto t0 = LossHold::Time{} + 1h;
  Planner p(running_with_default());
  LossHold h(250ms);
  const LivenessEvent fr{W::kControl, 2, false, 100, "control.3"};
  ASSERT_FALSE(h.hold(p.state(), fr, t0));  // its partner RR is alive: the rules see it at once
  EXPECT_TRUE(p.handle(fr).empty());
  const LivenessEvent rr{W::kControl, 3, false, 100, "control.4"};
  ASSERT_TRUE(h.hold(p.state(), rr, t0 + 10ms));  // RR would leave the right side without torque
  EXPECT_EQ(h.next_due(), t0 + 260ms);
  EXPECT_TRUE(h.due(t0 + 259ms).empty());
  const auto back = h.cancel(3);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->loss.name, "control.4");
  EXPECT_EQ(back->since, t0 + 10ms);
  EXPECT_FALSE(h.cancel(3));  // once
  EXPECT_FALSE(h.next_due());
  EXPECT_TRUE(h.due(t0 + 10s).empty());
  EXPECT_EQ(p.state().mode, PlannerMode::kRunning);
  EXPECT_TRUE(p.state().lost[2]);
  EXPECT_FALSE(p.state().lost[3]);

  // The same events without the hold: safe shutdown.
  Planner q(running_with_default());
  LossHold none(0ms);
  EXPECT_FALSE(none.hold(q.state(), fr, t0));
  q.handle(fr);
  EXPECT_FALSE(none.hold(q.state(), rr, t0 + 10ms));
  EXPECT_EQ(kinds(q.handle(rr)), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));
}

// Still lost when the hold is over: the rules see the loss then, and shut down.
TEST(PlannerLossHold, ALossThatOutlastsTheHoldReachesTheRules) {
  const auto t0 = LossHold::Time{} + 1h;
  Planner p(running_with_default());
  LossHold h(250ms);
  p.handle(LivenessEvent{W::kControl, 0, false, 50, "control.1"});
  const LivenessEvent fl{W::kControl, 1, false, 60, "control.2"};
  ASSERT_TRUE(h.hold(p.state(), fl, t0));
  EXPECT_TRUE(h.due(t0 + 249ms).empty());
  const auto d = h.due(t0 + 250ms);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].loss.step, 60u);  // the step it was noticed at, for the outage window
  EXPECT_FALSE(h.cancel(1));       // given to the rules: nothing left to cancel
  EXPECT_EQ(kinds(p.handle(d[0].loss)), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));
  EXPECT_EQ(p.state().mode, PlannerMode::kShutdown);
}

// A loss due while its side is still driven (a hot standby on the wheel, or a live agent whose
// status lease lapsed) is held again, said once; when no wheel of the side is driven any more
// the rules see it. Nothing held at all: the driven flags change nothing.
TEST(PlannerLossHold, ALossOnADrivenSideIsHeldAgainUntilTheSideHasNoTorque) {
  const auto t0 = LossHold::Time{} + 1h;
  Planner p(running_with_default());
  LossHold h(250ms);
  p.handle(LivenessEvent{W::kControl, 3, false, 50, "control.4"});
  const LivenessEvent fr{W::kControl, 2, false, 60, "control.3"};
  ASSERT_TRUE(h.hold(p.state(), fr, t0));
  std::vector<LossHold::Held> again;
  EXPECT_TRUE(h.due(t0 + 250ms, {false, false, true, false}, &again).empty());  // its own wheel
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].loss.name, "control.3");
  EXPECT_EQ(h.next_due(), t0 + 500ms);
  again.clear();
  EXPECT_TRUE(h.due(t0 + 500ms, {false, false, false, true}, &again).empty());  // its partner's
  EXPECT_TRUE(again.empty()) << "said once";
  const auto d = h.due(t0 + 750ms, {true, true, false, false}, &again);  // the other side's wheels only
  ASSERT_EQ(d.size(), 1u);
  EXPECT_TRUE(d[0].driven);
  EXPECT_TRUE(again.empty());
  EXPECT_FALSE(h.cancel(2));
  EXPECT_EQ(kinds(p.handle(fr)), (std::vector<K>{K::kTaskDisable, K::kSafeShutdown, K::kAwaitOperator}));

  LossHold idle(250ms);
  EXPECT_TRUE(idle.due(t0, {true, true, true, true}, &again).empty());
  EXPECT_FALSE(idle.next_due());
}

// After the planner ran late, a loss noticed before the stretch's end waits until then, and so
// does one already held.
TEST(PlannerLossHold, AfterALateRunTheHoldIsStretched) {
  const auto t0 = LossHold::Time{} + 1h;
  PlannerState s = running_with_default();
  s.lost[0] = true;
  s.lost[2] = true;
  LossHold h(250ms);
  ASSERT_TRUE(h.hold(s, {W::kControl, 1, false, 5, "control.2"}, t0));
  EXPECT_EQ(h.next_due(), t0 + 250ms);
  h.stretch(t0 + 800ms);
  EXPECT_EQ(h.next_due(), t0 + 800ms);
  ASSERT_TRUE(h.hold(s, {W::kControl, 3, false, 6, "control.4"}, t0 + 100ms));
  EXPECT_TRUE(h.due(t0 + 799ms).empty());
  const auto d = h.due(t0 + 800ms);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].loss.name, "control.2");  // oldest first
  EXPECT_EQ(d[1].loss.name, "control.4");
  // A loss noticed after the stretch is held for `hold` again.
  ASSERT_TRUE(h.hold(s, {W::kControl, 1, false, 7, "control.2"}, t0 + 2s));
  EXPECT_EQ(h.next_due(), t0 + 2250ms);
}

// Only a loss that completes a side, in a running or learning planner, is held.
TEST(PlannerLossHold, EveryOtherEventGoesThroughAtOnce) {
  const auto t0 = LossHold::Time{} + 1h;
  LossHold h(250ms);
  PlannerState s = running_with_default();
  EXPECT_FALSE(h.hold(s, {W::kControl, 1, false, 1, "control.2"}, t0));  // partner alive
  s.lost[0] = true;
  EXPECT_FALSE(h.hold(s, {W::kControl, 2, false, 1, "control.3"}, t0));  // other side
  EXPECT_FALSE(h.hold(s, {W::kControl, 1, true, 1, "control.2"}, t0));   // a return
  EXPECT_FALSE(h.hold(s, {W::kMonitor, 0, false, 1, "monitor"}, t0));
  EXPECT_FALSE(h.hold(s, {W::kControl, 9, false, 1, "control.10"}, t0));  // bad index
  EXPECT_FALSE(h.cancel(-1));
  PlannerState idle = s;
  idle.mode = PlannerMode::kIdle;
  EXPECT_FALSE(h.hold(idle, {W::kControl, 1, false, 1, "control.2"}, t0));  // nothing to shut down
  PlannerState learning = s;
  learning.mode = PlannerMode::kLearning;
  EXPECT_TRUE(h.hold(learning, {W::kControl, 1, false, 1, "control.2"}, t0));
  EXPECT_FALSE(h.next_due() == std::nullopt);
}

}  // namespace
}  // namespace marc::brains

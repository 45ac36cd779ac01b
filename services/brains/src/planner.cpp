#include "marc/brains/planner.hpp"

#include <algorithm>
#include <string>
#include <utility>

namespace marc::brains {
namespace {

constexpr std::size_t kUnc = kFaultVectorSize - 1;
const char* const kModuleNames[kFaultVectorSize] = {"enc1", "enc2", "enc3", "enc4", "gps", "ins", "unc"};

Action act(ActionKind k, std::string reason, std::string id = {}, int module = -1, double value = 0.0) {
  return Action{k, std::move(reason), std::move(id), module, value};
}

std::string fv_string(const FaultSignature& f) {
  std::string s = "{";
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (i) s += ",";
    s += std::to_string(f[i]);
  }
  return s + "}";
}

// Latched sensors count as faulty in the signature even when the monitor reads them as 1.
FaultSignature effective_signature(const FaultSignature& f, const ResourceMemory& m) {
  FaultSignature s = f;
  for (std::size_t i = 0; i < kNumSensorModules; ++i) {
    if (m.excluded[i] && s[i] == 1) s[i] = 2;
  }
  return s;
}

// The starting point is `preferred` when it is still stored (a resumed order's), else the
// closest stored controller to `sig`, else none.
void begin_learning(Decision& d, const FaultSignature& sig, const std::string& why, const std::string& preferred = {}) {
  PlannerState& s = d.next;
  d.actions.push_back(act(ActionKind::kDisableMonitor, "monitor off while learning: " + why));
  const auto kept = std::find_if(s.solutions.begin(), s.solutions.end(),
                                 [&](const ControllerSummary& c) { return !preferred.empty() && c.id == preferred; });
  const auto closest = kept != s.solutions.end() ? std::optional(*kept) : closest_controller(s.solutions, sig);
  const std::string start = closest ? closest->id : std::string{};
  d.actions.push_back(
      act(ActionKind::kSendController,
          closest ? "starting point: " + std::string(kept != s.solutions.end() ? "the order's" : "closest") +
                        " stored controller " + start + " (signature " + fv_string(closest->fault_signature) + ")"
                  : "no stored controller: learn from scratch",
          start));
  d.actions.push_back(act(ActionKind::kStartLearning, "learn a controller for " + fv_string(sig), start));
  s.mode = PlannerMode::kLearning;
  s.current_faults = sig;
  s.active_controller = start;
}

// Mode running with stored controller `id`: send it, monitor on, g2.
void run_controller(Decision& d, const std::string& id, const std::string& what) {
  d.actions.push_back(act(ActionKind::kSendController, what + " " + id, id));
  d.actions.push_back(act(ActionKind::kEnableMonitor, "monitor the task"));
  d.actions.push_back(act(ActionKind::kTaskEnable, "g2: run the task with " + id));
  d.next.mode = PlannerMode::kRunning;
  d.next.active_controller = id;
}

void shutdown(Decision& d, const std::string& why) {
  d.actions.push_back(act(ActionKind::kTaskDisable, "stop the task: " + why));
  d.actions.push_back(act(ActionKind::kSafeShutdown, "zero torque and brakes: " + why));
  d.actions.push_back(act(ActionKind::kAwaitOperator, "waiting for an operator reset"));
  d.next.mode = PlannerMode::kShutdown;
}

struct Rules {
  const PlannerState& in;
  Decision& d;

  void operator()(const StartTask&) {
    if (in.mode == PlannerMode::kShutdown) {
      d.reason = "start ignored: shut down, an operator reset is needed first";
      return;
    }
    if (in.mode != PlannerMode::kIdle) {
      d.reason = "start ignored: task already active";
      return;
    }
    const FaultSignature sig = effective_signature(kNoFaults, in.resources);
    const auto c = closest_controller(in.solutions, sig);
    if (!c) {
      d.reason = "start: solution memory empty, the first controller must be learned";
      d.next.learning_attempts = 0;
      begin_learning(d, sig, "no controller stored yet");
      return;
    }
    d.reason = "mode 1 (default): send the default controller, keep the strategy";
    run_controller(d, c->id, "default controller");
  }

  void operator()(const FaultVectorEvent& e) {
    if (in.mode != PlannerMode::kRunning) {
      d.reason = std::string("fault vector ignored in mode ") + to_string(in.mode);
      return;
    }
    std::vector<std::size_t> new_sensor_faults;
    for (std::size_t i = 0; i < kNumSensorModules; ++i) {
      if (e.f[i] != 1 && !in.resources.excluded[i]) new_sensor_faults.push_back(i);
    }
    const bool unc = e.f[kUnc] != 1;
    // The window covers steps [end - 63, end]; does it overlap the outage's [from, to]?
    const std::uint64_t window_start = e.end_step < 63 ? 0 : e.end_step - 63;
    const bool disturbed =
        e.end_step != 0 && in.outage_to != 0 && e.end_step >= in.outage_from && window_start <= in.outage_to;
    if ((!new_sensor_faults.empty() || unc) && disturbed) {
      d.reason = "alarm " + fv_string(e.f) + " of window " + std::to_string(e.window_index) + " (steps to " +
                 std::to_string(e.end_step) + ") explained by the agent outage of steps " +
                 std::to_string(in.outage_from) + ".." + std::to_string(in.outage_to) + ": not acted on";
      return;
    }
    const bool fresh = in.windows_on_learned >= 0 && in.windows_on_learned < kRelearnWindows;
    if (in.windows_on_learned >= 0) d.next.windows_on_learned = in.windows_on_learned + 1;
    if (new_sensor_faults.empty() && !unc) {
      d.reason = "mode 1 (default): no new fault " + fv_string(e.f) + ", keep the strategy (latched exclusions stay)";
      if (in.windows_on_learned >= 0 && !fresh) {  // the learned controller held: it solved the fault
        d.next.relearns = 0;
        d.next.windows_on_learned = -1;
      }
      return;
    }
    if (unc) {
      d.next.relearns = fresh ? in.relearns + 1 : 0;
      if (!fresh) d.next.windows_on_learned = -1;
      if (d.next.relearns > in.max_relearns) {
        d.reason = "mode 4: f_unc " + fv_string(e.f) + " came back within " + std::to_string(kRelearnWindows) +
                   " windows of each of the last " + std::to_string(d.next.relearns) +
                   " learned controllers: no controller solves it, safe shutdown";
        shutdown(d, "unlearnable fault " + fv_string(in.current_faults) + " (relearned " + std::to_string(in.relearns) +
                        " times)");
        return;
      }
    }
    d.reason = "mode 2 (fault detected) " + fv_string(e.f) + " window " + std::to_string(e.window_index);
    d.actions.push_back(
        act(ActionKind::kTaskDisable, "g3: fault " + fv_string(e.f) + ", agents save parameters and stop"));
    for (std::size_t i : new_sensor_faults) {
      d.next.resources.r[i] = ResourceMemory::kExcludedR;
      d.next.resources.excluded[i] = true;
      d.actions.push_back(act(ActionKind::kSetSensorR,
                              std::string("mode 3 (sensor fault): exclude ") + kModuleNames[i] +
                                  ", R -> very large, latched until operator reset",
                              {}, static_cast<int>(i), ResourceMemory::kExcludedR));
    }
    if (!unc) {
      d.reason += "; mode 3 (sensor fault): reconfigured the estimator, resume";
      d.actions.push_back(act(ActionKind::kTaskEnable, "g2: resume with the saved parameters"));
      return;
    }
    const FaultSignature sig = effective_signature(e.f, d.next.resources);
    d.next.learning_attempts = 0;
    // Solution memory (thesis §4.2): the controller learned last for this very signature is put in
    // without learning — when the fault comes as a new one (not back within the watched windows
    // of a controller just put in: that is a relearn) and that controller is not the one running
    // (the fault came back on it: learn). The relearn guard watches its first windows.
    const auto same = std::find_if(in.solutions.rbegin(), in.solutions.rend(),
                                   [&](const ControllerSummary& c) { return c.fault_signature == sig; });
    if (!fresh && same != in.solutions.rend() && same->id != in.active_controller) {
      d.reason += "; mode 4 (actuator/unmodelled fault): M_s holds " + same->id + ", learned for " + fv_string(sig) +
                  ": reuse it without learning";
      run_controller(d, same->id, "reuse the controller stored for " + fv_string(sig) + ":");
      d.next.mode = PlannerMode::kRunning;
      d.next.active_controller = same->id;
      d.next.current_faults = sig;
      d.next.windows_on_learned = 0;
      return;
    }
    d.reason += "; mode 4 (actuator/unmodelled fault): learn a new controller";
    begin_learning(d, sig, "unmodelled fault");
  }

  void operator()(const LearningResult& e) {
    if (in.mode != PlannerMode::kLearning) {
      d.reason = std::string("learning result ignored in mode ") + to_string(in.mode);
      return;
    }
    if (e.success && e.controller) {
      const Controller& c = *e.controller;
      d.reason = "mode 4: learned " + c.id + ", store it in M_s and resume";
      d.next.solutions.push_back({c.id, in.current_faults});
      d.actions.push_back(act(ActionKind::kStoreController, "new solution for " + fv_string(in.current_faults), c.id));
      d.actions.push_back(act(ActionKind::kSendController, "run the learned controller", c.id));
      d.actions.push_back(act(ActionKind::kEnableMonitor, "learning done: monitor again"));
      d.actions.push_back(act(ActionKind::kTaskEnable, "g2: resume the task with " + c.id));
      d.next.mode = PlannerMode::kRunning;
      d.next.active_controller = c.id;
      d.next.learning_attempts = 0;
      d.next.windows_on_learned = 0;  // the relearn guard watches its first windows
      return;
    }
    d.next.learning_attempts = in.learning_attempts + 1;
    if (d.next.learning_attempts < in.max_learning_attempts) {
      d.reason = "learning failed (" + e.detail + "), retry from scratch";
      d.actions.push_back(act(ActionKind::kSendController, "retry: start from scratch"));
      d.actions.push_back(act(ActionKind::kStartLearning, "retry " + std::to_string(d.next.learning_attempts + 1)));
      return;
    }
    d.reason = "mode 4: no controller can be learned (" + e.detail + "): safe shutdown";
    shutdown(d, "unlearnable fault " + fv_string(in.current_faults));
  }

  void operator()(const AgentStatusEvent& e) {
    if (e.agent < 0 || e.agent >= kNumControlAgents) {
      d.reason = "agent status ignored: bad agent index " + std::to_string(e.agent);
      return;
    }
    d.next.agents[static_cast<std::size_t>(e.agent)] = e.status;
    d.reason = "agent " + std::to_string(e.agent + 1) + " status recorded";
    if (e.status == AgentStatus::kFailed && (in.mode == PlannerMode::kLearning || in.mode == PlannerMode::kRunning)) {
      d.reason = "control agent " + std::to_string(e.agent + 1) + " failed: safe shutdown";
      shutdown(d, "control agent " + std::to_string(e.agent + 1) + " failed");
    }
  }

  void operator()(const LearnRequest& e) {
    if (in.mode != PlannerMode::kRunning) {
      d.reason = std::string("learning request ignored in mode ") + to_string(in.mode);
      return;
    }
    d.reason = "operator orders learning (" + e.why + ")";
    d.actions.push_back(act(ActionKind::kTaskDisable, "g3: learning ordered by the operator"));
    d.next.learning_attempts = 0;
    begin_learning(d, effective_signature(in.current_faults, in.resources), "operator: " + e.why);
  }

  void operator()(const LivenessEvent& e) {
    // The steps this outage disturbs.
    if (e.step != 0) {
      const std::uint64_t from = e.step > kOutageBefore ? e.step - kOutageBefore : 1;
      const std::uint64_t to = e.step + kOutageSettle;
      if (in.outage_to == 0 || from > in.outage_to) {
        d.next.outage_from = from;
      }
      d.next.outage_to = std::max(to, in.outage_to == 0 || from > in.outage_to ? 0 : in.outage_to);
    }
    if (e.who == LivenessEvent::Who::kOther) {
      d.reason = e.name + (e.alive ? " back" : " lost") + ": alarms of the windows around it are not acted on";
      return;
    }
    if (e.who == LivenessEvent::Who::kMonitor) {
      d.next.fdd_available = e.alive;
      d.reason = e.alive ? "monitor back: fault detection and diagnosis again"
                         : "monitor lost (liveliness): the system runs without fault detection until it is back";
      return;
    }
    if (e.agent < 0 || e.agent >= kNumControlAgents) {
      d.reason = "liveliness ignored: bad agent index " + std::to_string(e.agent);
      return;
    }
    const auto k = static_cast<std::size_t>(e.agent);
    d.next.lost[k] = !e.alive;
    const std::string who = "control agent " + std::to_string(e.agent + 1);
    if (e.alive) {
      d.reason = who + " back: its motor is driven again";
      return;
    }
    // Wheels 1 RL, 2 FL (left side), 3 FR, 4 RR (right side).
    const bool left_gone = d.next.lost[0] && d.next.lost[1];
    const bool right_gone = d.next.lost[2] && d.next.lost[3];
    const bool active = in.mode == PlannerMode::kRunning || in.mode == PlannerMode::kLearning;
    if ((left_gone || right_gone) && active) {
      d.reason = who + " lost: no torque on the " + std::string(left_gone ? "left" : "right") +
                 " side (as case 3c): safe shutdown";
      shutdown(d, "control agents of one side lost");
      return;
    }
    d.reason = who +
               " lost (liveliness): the plant's watchdog zeroes its motor; one motor is "
               "tolerated (case 3a), carry on until it is back";
  }

  void operator()(const Resume& e) {
    const ModeRecord& r = e.record;
    if (in.mode != PlannerMode::kIdle) {
      d.reason = std::string("resume ignored: already in mode ") + to_string(in.mode);
      return;
    }
    const auto stored = [&](const std::string& id) {
      return std::any_of(in.solutions.begin(), in.solutions.end(), [&](const auto& c) { return c.id == id; });
    };
    const auto restore = [&] {
      d.next.current_faults = r.faults;
      d.next.learning_attempts = std::max(0, r.learning_attempts);
      d.next.relearns = std::max(0, r.relearns);
      d.next.windows_on_learned = std::max(-1, r.windows_on_learned);
    };
    switch (r.mode) {
      case PlannerMode::kIdle:
        d.reason = "resume: idle before the restart (an operator reset): idle until an operator start";
        return;
      case PlannerMode::kRunning:
        if (!stored(r.active_controller)) {
          (*this)(StartTask{});
          d.reason = "resume: the stored running controller '" + r.active_controller + "' is not in M_s; " + d.reason;
          return;
        }
        restore();
        d.reason = "resume: mode running with controller " + r.active_controller + " for " + fv_string(r.faults);
        run_controller(d, r.active_controller, "restored controller");
        return;
      case PlannerMode::kLearning:
        restore();
        d.reason = "resume: mode learning for " + fv_string(r.faults) +
                   (r.order_seq != 0 ? ", the order of step " + std::to_string(r.order_step) + " again"
                                     : ", ordered now (the restart came before the order was sent)");
        begin_learning(d, r.faults, r.order_seq != 0 ? "restored order" : "restored", r.active_controller);
        return;
      case PlannerMode::kShutdown:
        restore();
        d.next.active_controller = r.active_controller;
        d.reason = "resume: shut down before the restart: stay shut down until an operator reset";
        shutdown(d, "restored after a planner restart");
        return;
    }
  }

  void operator()(const OperatorReset&) {
    d.reason = "operator reset: clear the exclusion latches, back to idle";
    for (std::size_t i = 0; i < kNumSensorModules; ++i) {
      if (in.resources.excluded[i]) {
        d.actions.push_back(act(ActionKind::kSetSensorR, std::string("operator reset: re-enable ") + kModuleNames[i],
                                {}, static_cast<int>(i), in.resources.r_nominal[i]));
      }
      d.next.resources.excluded[i] = false;
      d.next.resources.r[i] = in.resources.r_nominal[i];
    }
    if (in.mode == PlannerMode::kRunning || in.mode == PlannerMode::kLearning) {
      d.actions.push_back(act(ActionKind::kTaskDisable, "operator reset stops the task"));
    }
    d.next.mode = PlannerMode::kIdle;
    d.next.learning_attempts = 0;
    d.next.relearns = 0;
    d.next.windows_on_learned = -1;
    d.next.current_faults = kNoFaults;
    d.next.active_controller.clear();
  }
};

}  // namespace

ModeRecord mode_record(const PlannerState& s, const ModeRecord& order) {
  ModeRecord r;
  r.mode = s.mode;
  r.faults = s.current_faults;
  r.active_controller = s.active_controller;
  r.learning_attempts = s.learning_attempts;
  r.relearns = s.relearns;
  r.windows_on_learned = s.windows_on_learned;
  if (s.mode == PlannerMode::kLearning && order.mode == PlannerMode::kLearning) {
    r.order_seq = order.order_seq;
    r.order_step = order.order_step;
    r.order_budget = order.order_budget;
  }
  r.launch = order.launch;
  return r;
}

std::optional<ControllerSummary> closest_controller(const std::vector<ControllerSummary>& ms, const FaultSignature& f) {
  std::optional<ControllerSummary> best;
  int best_d = 1 << 30;
  for (const auto& c : ms) {  // oldest first; "<=" lets the most recent win ties
    int dist = 0;
    for (std::size_t i = 0; i < f.size(); ++i) dist += (c.fault_signature[i] != f[i]) ? 1 : 0;
    if (dist <= best_d) {
      best_d = dist;
      best = c;
    }
  }
  return best;
}

Decision decide(const PlannerState& state, const PlannerEvent& event) {
  Decision d{state, {}, {}};
  std::visit(Rules{state, d}, event);
  return d;
}

bool LossHold::hold(const PlannerState& state, const LivenessEvent& e, Time now) {
  if (hold_.count() <= 0 || e.who != LivenessEvent::Who::kControl || e.alive) return false;
  if (e.agent < 0 || e.agent >= kNumControlAgents) return false;
  const bool active = state.mode == PlannerMode::kRunning || state.mode == PlannerMode::kLearning;
  // Wheels 1 RL, 2 FL (left), 3 FR, 4 RR (right): index k's partner on its side is k ^ 1.
  const auto k = static_cast<std::size_t>(e.agent);
  if (!active || !state.lost[k ^ 1u]) return false;
  if (!held_[k]) held_[k] = Held{e, now, std::max(now + hold_, stretched_)};
  return true;
}

void LossHold::stretch(Time until) {
  stretched_ = std::max(stretched_, until);
  for (auto& h : held_) {
    if (h) h->due = std::max(h->due, until);
  }
}

std::optional<LossHold::Held> LossHold::cancel(int agent) {
  if (agent < 0 || agent >= kNumControlAgents) return std::nullopt;
  return std::exchange(held_[static_cast<std::size_t>(agent)], std::nullopt);
}

std::vector<LossHold::Held> LossHold::due(Time now, const Driven& driven, std::vector<Held>* held_again) {
  std::vector<Held> out;
  for (std::size_t k = 0; k < held_.size(); ++k) {
    auto& h = held_[k];
    if (!h || h->due > now) continue;
    if (driven[k] || driven[k ^ 1u]) {
      if (!h->driven && held_again) held_again->push_back(*h);
      h->driven = true;
      h->due = now + hold_;
      continue;
    }
    out.push_back(std::move(*h));
    h.reset();
  }
  std::sort(out.begin(), out.end(), [](const Held& a, const Held& b) { return a.since < b.since; });
  return out;
}

std::optional<LossHold::Time> LossHold::next_due() const {
  std::optional<Time> t;
  for (const auto& h : held_) {
    if (h && (!t || h->due < *t)) t = h->due;
  }
  return t;
}

const char* to_string(ActionKind k) {
  switch (k) {
    case ActionKind::kSendController:
      return "send_controller";
    case ActionKind::kTaskEnable:
      return "task_enable(g2)";
    case ActionKind::kTaskDisable:
      return "task_disable(g3)";
    case ActionKind::kSetSensorR:
      return "set_sensor_r";
    case ActionKind::kEnableMonitor:
      return "enable_monitor";
    case ActionKind::kDisableMonitor:
      return "disable_monitor";
    case ActionKind::kStartLearning:
      return "start_learning";
    case ActionKind::kStoreController:
      return "store_controller";
    case ActionKind::kSafeShutdown:
      return "safe_shutdown";
    case ActionKind::kAwaitOperator:
      return "await_operator";
  }
  return "?";
}

const char* to_string(PlannerMode m) {
  switch (m) {
    case PlannerMode::kIdle:
      return "idle";
    case PlannerMode::kRunning:
      return "running";
    case PlannerMode::kLearning:
      return "learning";
    case PlannerMode::kShutdown:
      return "shutdown";
  }
  return "?";
}

}  // namespace marc::brains

// The planner's fault-tolerance parts as plain units (issue 17), beside LossHold: no DDS, no
// clock of their own (the time is an argument), each returning what the planner must do. The
// planner service (services/apps/planner) feeds them what the bus says and acts on the result.
//
//   StandbyArbiter   — hot standby: take over, step down, take the role back
//   LivenessTracker  — which agents are lost, from their status writers' liveliness and samples
//   CommandTracker   — commands sent, who has acknowledged them, re-sends, given up after N
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace marc::brains {

using SteadyTime = std::chrono::steady_clock::time_point;

// ---- hot standby --------------------------------------------------------------------------
// What this instance knows of its peer (the other planner of the pair) from its status.
struct PeerView {
  enum class Mode { kStarting, kStandby, kLearning, kActive };
  bool seen = false;  // a status sample of the peer arrived once
  bool lost = false;  // its status writer's liveliness is gone
  Mode mode = Mode::kStarting;
  int strength = 0;  // the ownership strength it reports
};

struct StandbyDecision {
  enum class Kind { kNone, kTakeOver, kStepDown };
  Kind kind = Kind::kNone;
  bool from_peer = false;  // take over from a peer that was active: its mode is the system's
  std::string why;
};

// The role goes to the strongest live instance: a passive one takes over when its peer is lost,
// stands by with less strength, or never showed up within `grace` of this one's start; an
// active one steps down when a stronger peer is active (the primary taking the role back). A
// passive one takes the role back from a weaker active peer only when it has mirrored the
// peer's state (`in_sync`, asked only then: it reads the memory) and the peer is not in a
// learning session.
StandbyDecision arbitrate(bool active, int own_strength, const PeerView& peer, const std::function<bool()>& in_sync,
                          std::chrono::milliseconds since_start, std::chrono::milliseconds grace,
                          const std::string& peer_name);

// ---- liveness of the agents ---------------------------------------------------------------
// An agent (by id) is lost when the liveliness of its current status writer goes; a new writer
// of the same id (a restarted process) makes the old one's events stale. WriterId: what the bus
// names a writer by (bus::Guid in the service; anything ordered in a test). Role: the agent's.
template <class WriterId, class Role>
class LivenessTracker {
 public:
  enum class Change {
    kLost,       // its writer's liveliness expired (or it left)
    kBack,       // alive again: the same writer, or a new instance after a loss
    kRestarted,  // a new instance before the old one's loss was seen: an outage all the same
  };
  struct Event {
    Change change;
    std::string id;
    Role role;
    std::string how;
  };

  // A status sample of `id` from `writer` (the caller leaves out its own).
  std::optional<Event> sample(const std::string& id, Role role, const WriterId& writer, std::uint32_t pid) {
    auto& w = writers_[writer];
    w.id = id;
    w.role = role;
    auto it = current_.find(id);
    if (it != current_.end() && it->second == writer) return std::nullopt;
    const bool known = it != current_.end();
    const bool was_lost = known && lost_.count(id) != 0;
    current_[id] = writer;
    const std::string instance = "a new instance (pid " + std::to_string(pid) + ")";
    if (was_lost) {
      lost_.erase(id);
      return Event{Change::kBack, id, role, instance};
    }
    if (known) return Event{Change::kRestarted, id, role, instance};
    return std::nullopt;
  }

  // The bus reports `writer`'s liveliness changed by `change` (+1 alive, -1 not alive). Events
  // of a writer never seen with a sample, or of an old instance, say nothing.
  std::optional<Event> liveliness(const WriterId& writer, int change) {
    const auto w = writers_.find(writer);
    if (w == writers_.end() || change == 0) return std::nullopt;
    const auto cur = current_.find(w->second.id);
    if (cur == current_.end() || !(cur->second == writer)) return std::nullopt;
    if (change < 0 && lost_.insert(w->second.id).second) {
      return Event{Change::kLost, w->second.id, w->second.role, "its status writer's liveliness expired"};
    }
    if (change > 0 && lost_.erase(w->second.id) != 0) {
      return Event{Change::kBack, w->second.id, w->second.role, "alive again"};
    }
    return std::nullopt;
  }

  bool is_lost(const std::string& id) const { return lost_.count(id) != 0; }
  const std::set<std::string>& lost() const { return lost_; }

 private:
  struct Writer {
    std::string id;
    Role role{};
  };
  std::map<WriterId, Writer> writers_;       // status writers seen
  std::map<std::string, WriterId> current_;  // the latest writer of each agent id
  std::set<std::string> lost_;               // agents whose current writer is not alive
};

// ---- command delivery ---------------------------------------------------------------------
// Commands sent and who has to acknowledge each (an agent acknowledges seq s by reporting a
// last command seq >= s). Unacknowledged ones are re-sent every `retry_after`; after
// `max_tries` sends a command is given up and reported with who never answered.
template <class Cmd>
class CommandTracker {
 public:
  struct GivenUp {
    std::uint64_t seq;
    Cmd cmd;
    std::vector<std::string> missing;  // sorted
    int tries;
  };
  struct Due {
    std::vector<Cmd> resend;  // send these again now (their tries are counted)
    std::vector<GivenUp> given_up;
  };

  CommandTracker(std::chrono::milliseconds retry_after, int max_tries)
      : retry_after_(retry_after), max_tries_(max_tries) {}

  // `cmd` (sequence number `seq`) was sent at `now`, once, to `waiting`.
  void sent(std::uint64_t seq, Cmd cmd, std::set<std::string> waiting, SteadyTime now) {
    if (waiting.empty()) return;
    pending_.push_back({seq, std::move(cmd), std::move(waiting), now, 1});
  }

  // `agent` reports it has taken every command up to `acked`: the seqs now acknowledged by all.
  std::vector<std::uint64_t> acknowledged(const std::string& agent, std::uint64_t acked) {
    std::vector<std::uint64_t> done;
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (acked >= it->seq) it->waiting.erase(agent);
      if (it->waiting.empty()) {
        done.push_back(it->seq);
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
    return done;
  }

  // What is due at `now`: re-sends, and the commands given up (removed).
  Due due(SteadyTime now) {
    Due d;
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (now - it->sent < retry_after_) {
        ++it;
        continue;
      }
      if (it->tries >= max_tries_) {
        d.given_up.push_back({it->seq, it->cmd, {it->waiting.begin(), it->waiting.end()}, it->tries});
        it = pending_.erase(it);
        continue;
      }
      d.resend.push_back(it->cmd);
      it->sent = now;
      ++it->tries;
      ++it;
    }
    return d;
  }

  // The earliest time something falls due (nothing pending: nullopt).
  std::optional<SteadyTime> next_due() const {
    std::optional<SteadyTime> t;
    for (const auto& p : pending_) {
      const SteadyTime at = p.sent + retry_after_;
      if (!t || at < *t) t = at;
    }
    return t;
  }

  void clear() { pending_.clear(); }
  std::size_t size() const { return pending_.size(); }

 private:
  struct Pending {
    std::uint64_t seq;
    Cmd cmd;
    std::set<std::string> waiting;
    SteadyTime sent;
    int tries;
  };
  std::chrono::milliseconds retry_after_;
  int max_tries_;
  std::vector<Pending> pending_;
};

}  // namespace marc::brains

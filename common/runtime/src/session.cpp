// The handshake of one side (see session.hpp).
#include "session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/core/version.hpp"

namespace teleop::runtime {

transport::EndpointOptions endpoint_options(const SideOptions& o, int dof) {
  const config::Scenario& sc = o.scenario;
  // The incoming direction's link: the master receives the backward one (dT_s), the slave the
  // forward one (dT_m).
  const config::DirectionConfig& in_dir =
      o.side == Side::kMaster ? sc.network.backward : sc.network.forward;
  transport::EndpointOptions eo;
  eo.domain = o.domain;
  eo.side = o.side;
  eo.peers = o.peers;
  eo.interfaces = o.interfaces;
  eo.shim.link = in_dir.link;
  eo.shim.scope = in_dir.all_traffic ? netem::Scope::kAll : netem::Scope::kUserData;
  // The link model starts at the session's common start (establish_session sets the epoch): the
  // handshake before it is not delayed, or a forward delay longer than the start's lead would
  // bring the master's proposed start to the slave after it had passed.
  eo.shim.epoch_mode = netem::EpochMode::kExplicit;
  eo.limits.dof = static_cast<std::uint32_t>(dof);
  eo.clock.mode = o.clock_mode;
  eo.inject_clock_offset_ns = o.inject_clock_offset_ns;
  eo.security = o.security;
  const control::SafetyParams safety = config::safety_for(sc, o.side);
  if (safety.enabled) {
    eo.deadline_in_s = safety.watchdog_age_s;
    eo.deadline_out_s = config::safety_for(sc, other(o.side)).watchdog_age_s;
  }
  return eo;
}

transport::SessionDigest session_digest(const SideOptions& o, int dof) {
  transport::SessionDigest mine;
  mine.side = to_string(o.side);
  mine.dof = static_cast<std::uint32_t>(dof);
  mine.controller = config::to_string(o.scenario.controller);
  mine.scenario_hash = transport::hash_text(o.scenario.text);
  mine.scenario_name = o.scenario.name;
  mine.software_version = kVersion;
  mine.clock_mode = transport::to_string(o.clock_mode);
  mine.period_ns = static_cast<std::uint64_t>(std::llround(o.scenario.simulation.step_s * 1e9));
  // What an observer needs to draw this side's arm.
  const std::vector<double>& lengths = config::side_config(o.scenario, o.side).plant.length_m;
  for (std::size_t k = 0; k < lengths.size() && k < mine.link_length_m.size(); ++k)
    mine.link_length_m[k] = lengths[k];
  return mine;
}

namespace {

// t = 0 of the incoming link's model is the common start, as in teleop-sim (steady_clock is
// CLOCK_MONOTONIC on Linux); the shim delays nothing before this is called (EpochMode::kExplicit).
std::int64_t set_link_epoch(transport::Endpoint& ep, std::int64_t start_rt) {
  const std::int64_t start_mono = mono_ns() + (start_rt - ep.clock().now_ns());
  ep.shim().set_epoch(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(start_mono)));
  return start_mono;
}

SessionPlan leave(int code) {
  SessionPlan p;
  p.exit_code = code;
  return p;
}

std::string peers_text(const SideOptions& o) {
  if (o.peers.empty()) return "none (multicast discovery)";
  std::string out;
  for (const std::string& p : o.peers) out += (out.empty() ? "" : ", ") + p;
  return out;
}

// Waits for the other side's session digest, saying so at the start and every 10 s; on the
// timeout, the likely causes (exit 1).
std::optional<transport::SessionDigest> wait_for_peer_talking(transport::Endpoint& ep,
                                                              const SideOptions& o) {
  const char* name = to_string(o.side);
  const char* other_name = to_string(other(o.side));
  using std::chrono::milliseconds;
  const milliseconds timeout(static_cast<long>(o.wait_timeout_s * 1000));
  const milliseconds every(10'000);
  for (milliseconds waited(0); waited < timeout; waited += every) {
    const std::string when =
        waited.count() == 0
            ? ", giving up after " + std::to_string(std::lround(o.wait_timeout_s)) + " s"
            : "; " + std::to_string(waited.count() / 1000) + " s so far";
    if (!o.quiet)
      log::info(name, "waiting for the %s on domain %d, peers %s (Ctrl-C to stop%s)", other_name,
                o.domain, peers_text(o).c_str(), when.c_str());
    if (auto peer = ep.wait_for_peer(std::min(every, timeout - waited), *o.stop)) return peer;
    if (o.stop->load()) return std::nullopt;
  }
  // RTPS default ports (Fast DDS): 7400 + 250 domain + {0, 1} multicast, + {10, 11} + 2 p unicast
  // for participant p of the host (the two sides on one host: p = 0, 1).
  const int base = 7400 + 250 * o.domain;
  log::error(
      name,
      "the %s did not appear within %.0f s (domain %d, peers %s). Likely causes:\n"
      "  - the %s runs on another --domain (this side: %d);\n"
      "  - one side uses DDS-Security and the other not (this side: %s);\n"
      "  - a wrong --peer (it takes the %s's address) or --interface (this side's own "
      "address);\n"
      "  - a firewall between the hosts dropping the RTPS ports of domain %d: UDP %d-%d "
      "(multicast discovery) and %d-%d (unicast, participants 0 and 1 of a host).",
      other_name, o.wait_timeout_s, o.domain, peers_text(o).c_str(), other_name, o.domain,
      o.security.enabled ? "secured, --security-dir or the scenario's security" : "not secured",
      other_name, o.domain, base, base + 1, base + 10, base + 13);
  return std::nullopt;
}

// Whether the peer runs this side's dof, controller and scenario; if not, says why.
bool compatible(const transport::SessionDigest& peer, const transport::SessionDigest& mine,
                const char* name) {
  if (peer.dof == mine.dof && peer.controller == mine.controller &&
      peer.scenario_hash == mine.scenario_hash)
    return true;
  log::error(name,
             "refusing the %s: it runs dof %u, controller %s, scenario '%s' (hash %016llx); "
             "this side runs dof %u, controller %s, scenario '%s' (hash %016llx)",
             peer.side.c_str(), peer.dof, peer.controller.c_str(), peer.scenario_name.c_str(),
             static_cast<unsigned long long>(peer.scenario_hash), mine.dof, mine.controller.c_str(),
             mine.scenario_name.c_str(), static_cast<unsigned long long>(mine.scenario_hash));
  return false;
}

// Pins the peer and waits until its state topic matched; the exit code when it did not (130
// stopped, 1 timed out), 0 when it did.
int pin_and_match(transport::Endpoint& ep, const transport::SessionDigest& peer,
                  const SideOptions& o, std::chrono::milliseconds timeout) {
  // A restarted side knows the survivor's start already: its link model runs from that start
  // before the survivor's samples are let in, so none of them reaches the loop undelayed.
  if (peer.start_unix_ns > 0) set_link_epoch(ep, peer.start_unix_ns);
  // From here on only this participant's state writer is heard (docs/design.md#the-wire).
  ep.pin_peer(peer);
  if (ep.wait_matched(timeout, *o.stop)) return 0;
  if (o.stop->load()) return 130;
  log::error(to_string(o.side),
             "the %s's session was seen but its state topic never matched (%.0f s)",
             peer.side.c_str(), o.wait_timeout_s);
  return 1;
}

// The common start [CLOCK_REALTIME ns] into `start_rt`. A fresh pair: the slave says it is ready
// (-1), the master proposes a CLOCK_REALTIME instant, the slave adopts it, and both publish it. A
// side that restarts finds the survivor's start and rejoins the running session at the current
// step (in the safe hold until the survivor's samples are fresh). `peer` is the digest that
// carried the start. The exit code when there is none (130 stopped, 1 timed out), else 0.
int agree_start(transport::Endpoint& ep, transport::SessionDigest& mine,
                std::optional<transport::SessionDigest>& peer, const SideOptions& o,
                std::chrono::milliseconds timeout, std::int64_t& start_rt) {
  const char* name = to_string(o.side);
  if (peer->start_unix_ns > 0) {
    start_rt = peer->start_unix_ns;
  } else if (o.side == Side::kMaster) {
    // Only once the slave is ready: a slow start on its side (DDS-Security's handshake) would
    // otherwise make it join late.
    if (!ep.wait_for_peer_start(-1, timeout, *o.stop)) {
      if (o.stop->load()) return 130;
      log::error(name, "the slave matched but never said it was ready (%.0f s)", o.wait_timeout_s);
      return 1;
    }
    start_rt = ep.clock().now_ns() + static_cast<std::int64_t>(o.start_delay_s * 1e9);
  } else {
    mine.start_unix_ns = -1;
    ep.update_session(mine);
    peer = ep.wait_for_peer(timeout, *o.stop, /*with_start=*/true);
    if (!peer) {
      if (o.stop->load()) return 130;
      log::error(name, "the master matched but never proposed a start time (%.0f s)",
                 o.wait_timeout_s);
      return 1;
    }
    start_rt = peer->start_unix_ns;
  }
  return 0;
}

// The first step to run: 0 before the start; joining late, the first step far enough ahead to set
// up the threads and lock the memory (0.5 s), at most `steps`.
std::int64_t first_step(std::int64_t start_mono, std::int64_t period_ns, std::int64_t steps) {
  const std::int64_t now0 = mono_ns();
  if (now0 < start_mono) return 0;
  return std::min<std::int64_t>((now0 + 500'000'000 - start_mono + period_ns - 1) / period_ns,
                                steps);
}

// The line that says the session is on: rejoining at t, or matched and starting in how long.
void say_joined(const SessionPlan& plan, const SideOptions& o, transport::Endpoint& ep) {
  const char* name = to_string(o.side);
  const config::SimulationConfig& sim = o.scenario.simulation;
  if (plan.rejoin())
    log::info(name, "rejoining the %s's running session at t = %.3f s of %.1f s",
              plan.peer.side.c_str(), static_cast<double>(plan.k_first) * sim.step_s,
              sim.duration_s);
  else
    log::info(name, "matched the %s; running %.1f s from t0 in %.2f s", plan.peer.side.c_str(),
              sim.duration_s, static_cast<double>(plan.start_rt - ep.clock().now_ns()) * 1e-9);
}

}  // namespace

SessionPlan establish_session(transport::Endpoint& ep, transport::SessionDigest& mine,
                              const SideOptions& o) {
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  const std::int64_t steps = std::llround(sc.simulation.duration_s / h);
  const std::int64_t period_ns = std::llround(h * 1e9);
  const auto timeout = std::chrono::milliseconds(static_cast<long>(o.wait_timeout_s * 1000));

  std::optional<transport::SessionDigest> peer = wait_for_peer_talking(ep, o);
  if (o.stop->load()) return leave(130);
  if (!peer) return leave(1);
  if (!compatible(*peer, mine, to_string(o.side))) {
    // Let the other side see why before leaving: until it has acknowledged this side's digest,
    // at most the wait timeout. Discovery can be one-sided for seconds on a loaded host (this
    // side saw the peer's digest, the peer has not yet matched this side's writer); leaving
    // earlier left the peer waiting for a side that was gone.
    ep.flush_session(timeout);
    return leave(2);
  }
  if (const int code = pin_and_match(ep, *peer, o, timeout)) return leave(code);
  SessionPlan plan;
  if (const int code = agree_start(ep, mine, peer, o, timeout, plan.start_rt)) return leave(code);
  plan.peer = *peer;
  mine.start_unix_ns = plan.start_rt;
  ep.update_session(mine);
  plan.start_mono = set_link_epoch(ep, plan.start_rt);
  ep.set_session_clock(plan.start_mono, period_ns);
  plan.k_first = first_step(plan.start_mono, period_ns, steps);
  if (plan.k_first >= steps) {
    log::error(to_string(o.side), "the %s's session (started %.1f s ago) is already over",
               peer->side.c_str(), static_cast<double>(mono_ns() - plan.start_mono) * 1e-9);
    return leave(1);
  }
  if (!o.quiet) say_joined(plan, o, ep);
  return plan;
}

}  // namespace teleop::runtime

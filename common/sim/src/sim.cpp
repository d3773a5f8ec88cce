// The offline closed loop: both plants, both controllers, the channel in memory, the outputs.
#include "teleop/sim/sim.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "teleop/metrics/header.hpp"
#include "teleop/metrics/run_outputs.hpp"
#include "teleop/netem/delay_model.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/side/side_step.hpp"
#include "teleop/sim/packet_channel.hpp"
#include "teleop/sim/paper_channel.hpp"

namespace teleop::sim {
namespace {

namespace fs = std::filesystem;

// One direction of the channel in memory, in either semantics: the paper's (the delay model read
// at the receiver's time, the receiver reads the sender's history at t - dT) or the packet
// channel's (each sample its own fate at send time, exactly what the shim does on the wire).
template <int N>
class Direction {
 public:
  Direction(const netem::LinkConfig& link, const Sample<N>& initial, double h, bool packet,
            long steps)
      : packet_(packet),
        delay_(link),
        paper_(h, netem::max_delay_s(link), initial),
        pk_(link, initial, 2 * static_cast<std::size_t>(netem::max_delay_s(link) / h + 4)) {
    if (packet) trace_.reserve(static_cast<std::size_t>(steps));
  }

  /// The sample in use at step k; fills its age at use and transport delay into the receiver's
  /// record and returns the watchdog's age of it.
  const Sample<N>& receive(long k, double t, recording::SideRecord& rec) {
    if (packet_) {
      held_ = pk_.receive(t);
      rec.age = pk_.age_s(t);
      rec.delay = pk_.transport_s();
      watchdog_age_ = pk_.data_age_s(t);
      return held_;
    }
    const double dT = delay_.delay_s(static_cast<std::uint64_t>(k), t);
    held_ = paper_.read(k, dT);
    rec.age = rec.delay = dT;  // the paper's channel: the two coincide
    watchdog_age_ = dT;
    return held_;
  }
  double watchdog_age() const noexcept { return watchdog_age_; }

  void send(long k, double t, const Sample<N>& s) {
    if (!packet_) return paper_.push(s);
    const netem::Decision& d = pk_.send(k, t, s);
    trace_.push_back({t, d.delay_s, d.drop != netem::DropReason::kNone});
  }
  /// Packet mode: the per-packet fates, replayable on the wire or here (netem trace format).
  void save_trace(const fs::path& path) const {
    if (packet_) netem::save_trace(path.string(), trace_);
  }

 private:
  bool packet_;
  netem::Link delay_;
  PaperChannel<N> paper_;
  PacketChannel<N> pk_;
  Sample<N> held_;
  double watchdog_age_ = 0.0;
  std::vector<netem::TraceRow> trace_;
};

// A run's end for people: the first side that faulted, or "".
template <int N>
std::string fault_text(const side::SideStep<N>& m, const side::SideStep<N>& s, double h) {
  for (const side::SideStep<N>* st : {&m, &s}) {
    const control::SafetyCounters& c = st->supervisor().counters();
    if (c.fault == control::Fault::kNone) continue;
    char b[160];
    std::snprintf(b, sizeof b, "the %s faulted at t = %.3f s: %s", to_string(st->side()),
                  static_cast<double>(c.fault_step) * h, control::to_string(c.fault));
    return b;
  }
  return "";
}

template <int N>
SimResult run_closed_loop(const config::Scenario& sc, const SimOptions& opt) {
  const double h = sc.simulation.step_s;
  const long steps = std::lround(sc.simulation.duration_s / h);
  // The same per-side step as on the wire, one for each side.
  side::SideStep<N> master, slave;
  master.configure(sc, Side::kMaster);
  slave.configure(sc, Side::kSlave);
  const bool packet = sc.network.channel == config::ChannelSemantics::kPacket;
  Direction<N> fwd(sc.network.forward.link, master.initial(), h, packet, steps);
  Direction<N> bwd(sc.network.backward.link, slave.initial(), h, packet, steps);

  SimResult result;
  recording::HeaderInfo header = metrics::recording_header(sc, "teleop-sim");
  header.software_version = opt.software_version;
  metrics::RunOutputs out(opt.out_dir, header, {});
  result.recording_path = out.recording_path();
  result.trajectory_path = out.trajectory_path();
  result.metrics_path = out.metrics_path();
  recording::StepRecord rec;
  recording::SideRecord& rm = rec.of(Side::kMaster);
  recording::SideRecord& rs = rec.of(Side::kSlave);
  const auto wall0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * h;
    rec.t = t;
    if (opt.operator_replay) master.set_console_input(opt.operator_replay->at<N>(k));
    const Sample<N>& from_s = bwd.receive(k, t, rm);
    const Sample<N>& from_m = fwd.receive(k, t, rs);
    const Sample<N>& to_s = master.step(t, from_s, bwd.watchdog_age(), false, rm);
    const Sample<N>& to_m = slave.step(t, from_m, fwd.watchdog_age(), false, rs);
    fwd.send(k, t, to_s);
    bwd.send(k, t, to_m);
    out.add(rec);
    if ((k % 1000) == 999) {
      if (opt.progress) opt.progress(t + h, sc.simulation.duration_s);
      if (opt.stop && opt.stop->load(std::memory_order_relaxed)) {
        result.interrupted = true;
        break;
      }
    }
    // Diverged: this step's record holds the non-finite state (bounded = false); stop here.
    if (!to_s.q.allFinite() || !to_s.dq.allFinite() || !to_m.q.allFinite() || !to_m.dq.allFinite())
      break;
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  result.metrics = out.finish();
  if (!out.recording_error().empty())  // the run's figures are written; its recording is not whole
    throw std::runtime_error("the recording is incomplete: " + out.recording_error());
  result.fault = fault_text(master, slave, h);
  fwd.save_trace(fs::path(opt.out_dir) / "packets_forward.csv");
  bwd.save_trace(fs::path(opt.out_dir) / "packets_backward.csv");
  return result;
}

std::string resolve_recording(const std::string& run) {
  const fs::path p(run);
  if (!fs::is_directory(p)) return run;
  // A pair's run directory (deploy/demo.sh's run/: master/ and slave/) or one side's.
  if (fs::exists(p / "master" / recording::kFileName) ||
      fs::exists(p / "master" / recording::kOldFileName))
    return recording::path_in((p / "master").string());
  return recording::path_in(run);
}

}  // namespace

OperatorReplay load_operator_replay(const std::string& run) {
  OperatorReplay r;
  r.path = resolve_recording(run);
  if (!fs::exists(r.path))
    throw ConfigError("--operator-from " + run + ": no recording there (" + r.path + ")");
  recording::Contents c = recording::read(r.path);
  r.header = c.header;
  const std::string who =
      r.path + " (" + (c.header.producer.empty() ? "?" : c.header.producer) + "): ";
  if (!c.header.has_master)
    throw ConfigError(who +
                      "not a master's recording (it holds the slave's steps only); "
                      "--operator-from takes the master's");
  if (!(c.header.step_s > 0.0)) throw ConfigError(who + "its header has no step");
  r.step_s = c.header.step_s;
  // The scenario it ran must have had a console, or the console's fields say nothing.
  bool had_console = true;  // a recorded text that does not parse here: the fields decide below
  try {
    had_console = config::parse_scenario(c.header.scenario_text, r.path).op.console.enabled;
  } catch (const ConfigError&) {
  }
  if (!had_console)
    throw ConfigError(who +
                      "the scenario it ran has no operator.console: the recording holds "
                      "no console input");
  // One entry per step k = round(t / h) on the session's step grid.
  std::map<long, const recording::SideRecord*> by_k;
  for (const recording::StepRecord& s : c.steps) {
    if (!s.has(Side::kMaster)) continue;
    by_k[std::lround(s.t / r.step_s)] = &s.of(Side::kMaster);
  }
  if (by_k.empty()) throw ConfigError(who + "holds no master step");
  r.first_k = by_k.begin()->first;
  const long last = by_k.rbegin()->first;
  r.steps.reserve(static_cast<std::size_t>(last - r.first_k + 1));
  for (long k = r.first_k; k <= last; ++k) {
    const auto it = by_k.find(k);
    if (it == by_k.end()) {  // a step the recorder lost: the input before it, one step older
      OperatorReplay::Step s = r.steps.back();
      s.age_s += r.step_s;
      r.steps.push_back(s);
      ++r.gaps;
      continue;
    }
    const recording::SideRecord& m = *it->second;
    OperatorReplay::Step s;
    s.q_ref = m.op_in;
    const unsigned flags = static_cast<unsigned>(m.op_flags);
    s.received = std::isfinite(m.op_age);
    s.engaged = (flags & scenario::kConsoleEngaged) != 0;
    s.stop = (flags & scenario::kConsoleStopPressed) != 0;
    s.age_s = s.received ? m.op_age : 0.0;
    if (s.received) ++r.received;
    r.steps.push_back(s);
  }
  if (r.received == 0)
    throw ConfigError(who + "no console input in its " + std::to_string(r.steps.size()) +
                      " steps (op_age is never set: no console fed it, or it was made before "
                      "the console's fields)");
  return r;
}

void check_operator_replay(const OperatorReplay& replay, const config::Scenario& sc) {
  const std::string src = sc.source_path.empty() ? "the scenario" : sc.source_path;
  if (!sc.op.console.enabled)
    throw ConfigError(src +
                      ": no operator.console: the replayed console input would act on "
                      "nothing (docs/controller.md#replaying-a-session)");
  if (replay.header.dof != 0 && replay.header.dof != sc.dof)
    throw ConfigError(src + ": dof = " + std::to_string(sc.dof) + ", the recording " + replay.path +
                      " has dof = " + std::to_string(replay.header.dof));
  if (std::abs(replay.step_s - sc.simulation.step_s) > 1e-12)
    throw ConfigError(src + ": simulation.step_s = " + std::to_string(sc.simulation.step_s) +
                      ", the recording " + replay.path + " stepped at " +
                      std::to_string(replay.step_s) + " s");
}

void apply_seed(config::Scenario& sc, std::uint64_t seed) {
  // Every stream of each link: loss, duplication, regime switching, the delay model's noise and
  // each regime's (netem::reseed). Shared noise: the backward delay model takes the forward seed.
  netem::reseed(sc.network.forward.link, seed, seed);
  netem::reseed(sc.network.backward.link, seed + 1, sc.network.shared_noise ? seed : seed + 1);
}

SimResult run(const config::Scenario& scenario, const SimOptions& options) {
  config::Scenario sc = scenario;
  if (options.operator_replay) check_operator_replay(*options.operator_replay, sc);
  if (options.seed) apply_seed(sc, *options.seed);
  {  // the loader checks this too; a scenario built in code must not get past it either
    Problems problems;
    config::check_channel(sc.network, problems);
    problems.throw_if_any(sc.source_path);
  }
  if (sc.dof == 2) return run_closed_loop<2>(sc, options);
  if (sc.dof == 3) return run_closed_loop<3>(sc, options);
  throw ConfigError(sc.source_path + ": dof = " + std::to_string(sc.dof) + ": must be 2 or 3");
}

}  // namespace teleop::sim

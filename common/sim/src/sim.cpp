// The offline closed loop: both plants, both controllers, the channel in memory, the outputs.
#include "teleop/sim/sim.hpp"

#include <stdexcept>
#include <chrono>
#include <cstdio>
#include <filesystem>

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

}  // namespace

void apply_seed(config::Scenario& sc, std::uint64_t seed) {
  // Every stream of each link: loss, duplication, regime switching, the delay model's noise and
  // each regime's (netem::reseed). Shared noise: the backward delay model takes the forward seed.
  netem::reseed(sc.network.forward.link, seed, seed);
  netem::reseed(sc.network.backward.link, seed + 1, sc.network.shared_noise ? seed : seed + 1);
}

SimResult run(const config::Scenario& scenario, const SimOptions& options) {
  config::Scenario sc = scenario;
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

// The offline closed loop: both plants, both controllers, the paper channel, recorder and metrics.
#include "teleop/sim/sim.hpp"

#include <chrono>
#include <filesystem>

#include "teleop/netem/delay_model.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/side/side_step.hpp"
#include "teleop/sim/packet_channel.hpp"
#include "teleop/sim/paper_channel.hpp"
#include "teleop/metrics/header.hpp"
#include "teleop/metrics/trajectory_csv.hpp"

namespace teleop::sim {
namespace {

template <int N>
void copy(const Vec<N>& v, std::vector<double>& out) {
  for (int k = 0; k < N; ++k) out[static_cast<size_t>(k)] = v(k);
}

template <int N>
SimResult run_dof(const config::Scenario& sc, const SimOptions& opt) {
  namespace fs = std::filesystem;
  const double h = sc.simulation.step_s;
  const long steps = std::lround(sc.simulation.duration_s / h);

  // The same per-side step as on the wire, one for each side.
  side::SideStep<N> master, slave;
  master.configure(sc, Side::kMaster);
  slave.configure(sc, Side::kSlave);
  const Sample<N>& init_m = master.initial();
  const Sample<N>& init_s = slave.initial();
  const netem::LinkConfig& link_fwd = sc.network.forward.link;
  const netem::LinkConfig& link_bwd = sc.network.backward.link;
  const double max_fwd = netem::max_delay_s(link_fwd), max_bwd = netem::max_delay_s(link_bwd);
  const bool packet = sc.network.channel == config::ChannelSemantics::kPacket;
  // Paper semantics: the delay model read at the receiver's time. Packet semantics: each sample
  // its own fate at send time, exactly what the shim does on the wire.
  netem::Link delay_fwd(link_fwd), delay_bwd(link_bwd);
  PaperChannel<N> to_slave(h, max_fwd, init_m);   // carries master samples
  PaperChannel<N> to_master(h, max_bwd, init_s);  // carries slave samples
  auto capacity = [h](double max_s) { return 2 * static_cast<std::size_t>(max_s / h + 4); };
  PacketChannel<N> pk_to_slave(link_fwd, init_m, capacity(max_fwd));
  PacketChannel<N> pk_to_master(link_bwd, init_s, capacity(max_bwd));
  std::vector<netem::TraceRow> trace_fwd, trace_bwd;  // per-packet fates, packet mode
  if (packet) {
    trace_fwd.reserve(static_cast<std::size_t>(steps));
    trace_bwd.reserve(static_cast<std::size_t>(steps));
  }

  fs::create_directories(opt.out_dir);
  SimResult result;
  result.recording_path = (fs::path(opt.out_dir) / "recording.pb").string();
  result.trajectory_path = (fs::path(opt.out_dir) / "trajectory.csv").string();
  result.metrics_path = (fs::path(opt.out_dir) / "metrics.json").string();

  recording::HeaderInfo header = metrics::recording_header(sc, "teleop-sim");
  header.software_version = opt.software_version;
  recording::Writer writer(result.recording_path, header);
  metrics::TrajectoryCsv csv(result.trajectory_path, N, metrics::decimation_for(sc.simulation.log_period_s, h));
  metrics::MetricsAccumulator metrics(header.controller, {sc.metrics.late_from_s, sc.metrics.settle_tol_rad,
                                                 sc.metrics.bound_limit, h});

  recording::StepRecord rec;
  rec.resize(N);
  const auto wall0 = std::chrono::steady_clock::now();

  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * h;
    const std::uint64_t idx = static_cast<std::uint64_t>(k);
    double dTm, dTs;  // master -> slave, slave -> master: age at use of the sample in use
    double dTm_tr, dTs_tr;  // its transport delay
    double age_m, age_s;  // the watchdogs' ages of the data in use (master's, slave's)
    Sample<N> from_s, from_m;
    if (packet) {
      from_s = pk_to_master.receive(t);
      from_m = pk_to_slave.receive(t);
      dTm = pk_to_slave.age_s(t);
      dTs = pk_to_master.age_s(t);
      dTm_tr = pk_to_slave.transport_s();
      dTs_tr = pk_to_master.transport_s();
      age_m = pk_to_master.data_age_s(t);
      age_s = pk_to_slave.data_age_s(t);
    } else {
      dTm = delay_fwd.delay_s(idx, t);
      dTs = delay_bwd.delay_s(idx, t);
      dTm_tr = dTm;  // the paper's channel: the two coincide
      dTs_tr = dTs;
      from_s = to_master.read(k, dTs);
      from_m = to_slave.read(k, dTm);
      age_m = dTs;
      age_s = dTm;
    }

    const side::StepResult<N>& m = master.step(t, from_s, age_m, false);
    const side::StepResult<N>& sl = slave.step(t, from_m, age_s, false);
    if (packet) {
      const netem::Decision& df = pk_to_slave.send(k, t, m.out);
      trace_fwd.push_back({t, df.delay_s, df.drop != netem::DropReason::kNone});
      const netem::Decision& db = pk_to_master.send(k, t, sl.out);
      trace_bwd.push_back({t, db.delay_s, db.drop != netem::DropReason::kNone});
    } else {
      to_slave.push(m.out);
      to_master.push(sl.out);
    }

    rec.t = t;
    copy<N>(m.out.q, rec.qm);
    copy<N>(sl.out.q, rec.qs);
    copy<N>(m.out.dq, rec.dqm);
    copy<N>(sl.out.dq, rec.dqs);
    copy<N>(m.e, rec.em);
    copy<N>(sl.e, rec.es);
    copy<N>(m.de, rec.dem);
    copy<N>(sl.de, rec.des);
    copy<N>(m.S, rec.sm);
    copy<N>(sl.S, rec.ss);
    copy<N>(m.tau, rec.fm);  // what acted: after the safe hold and the limits
    copy<N>(sl.tau, rec.fs);
    copy<N>(m.ext, rec.fh);
    copy<N>(sl.ext, rec.fe);
    rec.dtm = dTm;
    rec.dts = dTs;
    rec.dtm_transport = dTm_tr;
    rec.dts_transport = dTs_tr;
    rec.wm_norm = m.w_norm;
    rec.ws_norm = sl.w_norm;
    rec.mode_m = static_cast<int>(m.mode);
    rec.mode_s = static_cast<int>(sl.mode);
    rec.limits_m = m.limit_flags;
    rec.limits_s = sl.limit_flags;
    writer.write(rec);
    csv.add(rec);
    metrics.add(rec);

    if ((k % 1000) == 999) {
      if (opt.progress) opt.progress(t + h, sc.simulation.duration_s);
      if (opt.stop && opt.stop->load(std::memory_order_relaxed)) {
        result.interrupted = true;
        break;
      }
    }
    const bool finite = master.plant().q().allFinite() && slave.plant().q().allFinite() &&
                        master.plant().dq().allFinite() && slave.plant().dq().allFinite();
    if (!finite) break;  // diverged: the metrics say bounded = false; stop wasting time
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  writer.close();
  csv.close();
  result.metrics = metrics.finish();
  if (packet) {  // replayable on the wire or here (netem trace format)
    netem::save_trace((fs::path(opt.out_dir) / "packets_forward.csv").string(), trace_fwd);
    netem::save_trace((fs::path(opt.out_dir) / "packets_backward.csv").string(), trace_bwd);
  }
  std::FILE* f = std::fopen(result.metrics_path.c_str(), "w");
  if (!f) throw std::runtime_error(result.metrics_path + ": cannot create");
  const std::string json = metrics::to_json(result.metrics);
  std::fputs(json.c_str(), f);
  std::fclose(f);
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
  if (sc.dof == 2) return run_dof<2>(sc, options);
  if (sc.dof == 3) return run_dof<3>(sc, options);
  throw ConfigError(sc.source_path + ": dof = " + std::to_string(sc.dof) + ": must be 2 or 3");
}

}  // namespace teleop::sim

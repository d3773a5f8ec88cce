// The offline closed loop: both plants, both controllers, the paper channel, recorder and metrics.
#include "teleop/sim/sim.hpp"

#include <chrono>
#include <filesystem>

#include "teleop/control/side_controller.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/dynamics/plant.hpp"
#include "teleop/netem/delay_model.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/scenario/build.hpp"
#include "teleop/scenario/external.hpp"
#include "teleop/sim/packet_channel.hpp"
#include "teleop/sim/paper_channel.hpp"
#include "teleop/sim/trajectory_csv.hpp"

namespace teleop::sim {
namespace {

using scenario::arm_params;
using scenario::disturbance;
using scenario::integrator;
using scenario::to_vec;

template <int N>
void copy(const Vec<N>& v, std::vector<double>& out) {
  for (int k = 0; k < N; ++k) out[static_cast<size_t>(k)] = v(k);
}

template <int N>
SimResult run_dof(const config::Scenario& sc, const SimOptions& opt) {
  namespace fs = std::filesystem;
  const double h = sc.simulation.step_s;
  const long steps = std::lround(sc.simulation.duration_s / h);

  control::SideController<N> ctrl_m, ctrl_s;
  ctrl_m.configure(sc.controller, sc.master.aftc, sc.master.ftc, arm_params<N>(sc.master.nominal),
                   h);
  ctrl_s.configure(sc.controller, sc.slave.aftc, sc.slave.ftc, arm_params<N>(sc.slave.nominal), h);
  control::Supervisor<N> sup_m, sup_s;  // watchdog, safe hold and limits, as on the wire
  sup_m.configure(config::safety_for(sc, true), sc.master.limits, arm_params<N>(sc.master.nominal),
                  true, h);
  sup_s.configure(config::safety_for(sc, false), sc.slave.limits, arm_params<N>(sc.slave.nominal),
                  false, h);

  const dynamics::Integrator integ = integrator(sc.simulation.integrator);
  dynamics::Plant<N> plant_m(arm_params<N>(sc.master.plant), disturbance<N>(sc.master), integ);
  dynamics::Plant<N> plant_s(arm_params<N>(sc.slave.plant), disturbance<N>(sc.slave), integ);
  plant_m.set_state(to_vec<N>(sc.master.q0_rad), to_vec<N>(sc.master.dq0_rad_s));
  plant_s.set_state(to_vec<N>(sc.slave.q0_rad), to_vec<N>(sc.slave.dq0_rad_s));

  Sample<N> init_m, init_s;
  init_m.q = plant_m.q();
  init_s.q = plant_s.q();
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

  scenario::Operator<N> op(sc.op);
  scenario::Environment<N> env(sc.environment);

  fs::create_directories(opt.out_dir);
  SimResult result;
  result.recording_path = (fs::path(opt.out_dir) / "recording.pb").string();
  result.trajectory_path = (fs::path(opt.out_dir) / "trajectory.csv").string();
  result.metrics_path = (fs::path(opt.out_dir) / "metrics.json").string();

  recording::HeaderInfo header;
  header.software_version = opt.software_version;
  header.producer = "teleop-sim";
  header.scenario_path = sc.source_path;
  header.scenario_text = sc.text;
  header.controller = config::to_string(sc.controller);
  header.dof = N;
  header.step_s = h;
  header.seed = sc.network.forward.link.seed;
  header.late_from_s = sc.metrics.late_from_s;
  header.settle_tol_rad = sc.metrics.settle_tol_rad;
  header.bound_limit = sc.metrics.bound_limit;
  header.log_period_s = sc.simulation.log_period_s;
  recording::Writer writer(result.recording_path, header);
  TrajectoryCsv csv(result.trajectory_path, N, decimation_for(sc.simulation.log_period_s, h));
  MetricsAccumulator metrics(header.controller, {sc.metrics.late_from_s, sc.metrics.settle_tol_rad,
                                                 sc.metrics.bound_limit, h});

  recording::StepRecord rec;
  rec.resize(N);
  control::ControllerInput<N> in_m, in_s;
  control::ControllerOutput<N> out_m, out_s;
  const auto wall0 = std::chrono::steady_clock::now();

  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * h;
    const std::uint64_t idx = static_cast<std::uint64_t>(k);
    double dTm, dTs;  // master -> slave, slave -> master
    double age_m, age_s;  // the watchdogs' ages of the data in use (master's, slave's)
    Sample<N> from_s, from_m;
    if (packet) {
      from_s = pk_to_master.receive(t);
      from_m = pk_to_slave.receive(t);
      dTm = pk_to_slave.age_s(t);
      dTs = pk_to_master.age_s(t);
      age_m = pk_to_master.data_age_s(t);
      age_s = pk_to_slave.data_age_s(t);
    } else {
      dTm = delay_fwd.delay_s(idx, t);
      dTs = delay_bwd.delay_s(idx, t);
      from_s = to_master.read(k, dTs);
      from_m = to_slave.read(k, dTm);
      age_m = dTs;
      age_s = dTm;
    }

    in_m.q = plant_m.q();
    in_m.dq = plant_m.dq();
    in_m.ddq = plant_m.ddq();
    in_m.q_remote = from_s.q;
    in_m.dq_remote = from_s.dq;
    in_m.ddq_remote = from_s.ddq;
    in_s.q = plant_s.q();
    in_s.dq = plant_s.dq();
    in_s.ddq = plant_s.ddq();
    in_s.q_remote = from_m.q;
    in_s.dq_remote = from_m.dq;
    in_s.ddq_remote = from_m.ddq;
    Vec<N> tau_m, tau_s;
    sup_m.update(ctrl_m, in_m, age_m, false, out_m, tau_m);
    sup_s.update(ctrl_s, in_s, age_s, false, out_s, tau_s);

    const Vec<N> fh = op.torque(t, plant_m.q(), plant_m.dq());
    const Vec<N> fe_joint = env.joint_torque(t);
    const dynamics::Contact contact = env.contact(t, plant_s.arm(), plant_s.q());

    rec.t = t;
    copy<N>(plant_m.q(), rec.qm);
    copy<N>(plant_s.q(), rec.qs);
    copy<N>(plant_m.dq(), rec.dqm);
    copy<N>(plant_s.dq(), rec.dqs);

    plant_m.step(t, h, tau_m + fh, dynamics::Contact{});
    plant_s.step(t, h, tau_s + fe_joint, contact);

    Sample<N> sm, ss;
    sm.q = in_m.q;
    sm.dq = in_m.dq;
    sm.ddq = plant_m.ddq();
    ss.q = in_s.q;
    ss.dq = in_s.dq;
    ss.ddq = plant_s.ddq();
    if (packet) {
      const netem::Decision& df = pk_to_slave.send(k, t, sm);
      trace_fwd.push_back({t, df.delay_s, df.drop != netem::DropReason::kNone});
      const netem::Decision& db = pk_to_master.send(k, t, ss);
      trace_bwd.push_back({t, db.delay_s, db.drop != netem::DropReason::kNone});
    } else {
      to_slave.push(sm);
      to_master.push(ss);
    }

    copy<N>(out_m.e, rec.em);
    copy<N>(out_s.e, rec.es);
    copy<N>(out_m.de, rec.dem);
    copy<N>(out_s.de, rec.des);
    copy<N>(out_m.S, rec.sm);
    copy<N>(out_s.S, rec.ss);
    copy<N>(tau_m, rec.fm);  // what acted: after the safe hold and the limits
    copy<N>(tau_s, rec.fs);
    copy<N>(fh, rec.fh);
    copy<N>(Vec<N>(fe_joint + plant_s.contact_torque()), rec.fe);
    rec.dtm = dTm;
    rec.dts = dTs;
    rec.wm_norm = ctrl_m.weight_norm();
    rec.ws_norm = ctrl_s.weight_norm();
    rec.mode_m = static_cast<int>(sup_m.mode());
    rec.mode_s = static_cast<int>(sup_s.mode());
    rec.limits_m = sup_m.limit_flags();
    rec.limits_s = sup_s.limit_flags();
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
    const bool finite = plant_m.q().allFinite() && plant_s.q().allFinite() &&
                        plant_m.dq().allFinite() && plant_s.dq().allFinite();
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
  const std::string json = to_json(result.metrics);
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

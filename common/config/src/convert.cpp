// Conversion of each block of the Protobuf scenario to the plain structs, each value checked on
// the way (problems are collected, not thrown; docs/design.md#configuration).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "parts.hpp"

namespace teleop::config::detail {
namespace {

namespace gp = google::protobuf;

Sinusoid to_sinusoid(const pb::Sinusoid& s, Problems& pr, const std::string& path) {
  require_finite(pr, path + ".amplitude", s.amplitude());
  require_finite(pr, path + ".omega_rad_s", s.omega_rad_s());
  require_finite(pr, path + ".phase_rad", s.phase_rad());
  require_finite(pr, path + ".offset", s.offset());
  return {s.amplitude(), s.omega_rad_s(), s.phase_rad(), s.offset()};
}

std::vector<Sinusoid> to_sinusoids(const gp::RepeatedPtrField<pb::Sinusoid>& list, Problems& pr,
                                   const std::string& path) {
  std::vector<Sinusoid> out;
  for (int k = 0; k < list.size(); ++k) {
    out.push_back(to_sinusoid(list[k], pr, path + "[" + std::to_string(k) + "]"));
  }
  return out;
}

ArmConfig to_arm(const pb::Arm& a, int dof, Problems& pr, const std::string& path, bool present) {
  ArmConfig arm;
  if (!present) {
    pr.add(path, "", "missing (needs mass_kg and length_m, one per joint)");
    return arm;
  }
  arm.mass_kg.assign(a.mass_kg().begin(), a.mass_kg().end());
  arm.length_m.assign(a.length_m().begin(), a.length_m().end());
  arm.gravity_mps2 = a.gravity_mps2();
  require_size(pr, path + ".mass_kg", a.mass_kg_size(), dof, false);
  require_size(pr, path + ".length_m", a.length_m_size(), dof, false);
  for (size_t k = 0; k < arm.mass_kg.size(); ++k) {
    pr.require_positive(path + ".mass_kg[" + std::to_string(k) + "]", arm.mass_kg[k]);
  }
  for (size_t k = 0; k < arm.length_m.size(); ++k) {
    pr.require_positive(path + ".length_m[" + std::to_string(k) + "]", arm.length_m[k]);
  }
  pr.require_at_least(path + ".gravity_mps2", arm.gravity_mps2, 0.0);
  return arm;
}

control::AftcParams to_aftc(const pb::AftcGains& g) {
  control::AftcParams p;
  p.a1 = g.a1();
  p.a2 = g.a2();
  p.b1 = g.b1();
  p.b2 = g.b2();
  p.p1 = g.p1();
  p.p2 = g.p2();
  p.k1 = g.k1();
  p.delta = g.delta();
  p.c1 = g.c1();
  p.c2 = g.c2();
  p.p3 = g.p3();
  p.p4 = g.p4();
  p.phi = g.phi();
  p.gamma = g.gamma();
  p.mu = g.mu();
  p.cheb_order = g.cheb_order();
  p.input_scale = g.input_scale();
  p.gravity_ff = g.gravity_ff();
  p.torque_limit = g.torque_limit_nm();
  return p;
}

control::FtcParams to_ftc(const pb::FtcGains& g) {
  control::FtcParams p;
  p.beta = g.beta();
  p.gamma = g.gamma();
  p.K = g.k();
  p.eta = g.eta();
  p.phi = g.phi();
  p.edot = g.edot() == pb::DIRECT ? control::FtcEdot::kDirect : control::FtcEdot::kTransmitted;
  p.torque_limit = g.torque_limit_nm();
  return p;
}

control::PdParams to_pd(const pb::PdGains& g) {
  control::PdParams p;
  p.K = g.stiffness_nm_rad();
  p.B = g.damping_nms_rad();
  p.gravity_comp = g.gravity_comp();
  p.torque_limit = g.torque_limit_nm();
  return p;
}

control::WaveParams to_wave(const pb::WaveGains& g) {
  control::WaveParams p;
  p.b = g.impedance_nms_rad();
  p.master_damping = g.master_damping_nms_rad();
  p.slave_kd = g.slave_kd_nms_rad();
  p.slave_kp = g.slave_kp_nm_rad();
  p.drift_gain = g.drift_gain_per_s();
  p.tv_correction = g.tv_correction();
  p.max_tv_gain = g.max_tv_gain();
  p.gravity_comp = g.gravity_comp();
  p.torque_limit = g.torque_limit_nm();
  return p;
}

control::TdpaParams to_tdpa(const pb::TdpaGains& g) {
  control::TdpaParams p;
  p.K = g.stiffness_nm_rad();
  p.B = g.damping_nms_rad();
  p.local_damping = g.local_damping_nms_rad();
  p.velocity_floor = g.velocity_floor_rad_s();
  p.passivity = g.passivity();
  p.gravity_comp = g.gravity_comp();
  p.torque_limit = g.torque_limit_nm();
  return p;
}

TorqueWindow to_torque_window(const pb::TorqueWindow& w, int dof, Problems& pr,
                              const std::string& path) {
  TorqueWindow out;
  out.t_start_s = w.t_start_s();
  out.t_end_s = w.t_end_s();
  out.window_time = w.time_base() == pb::WINDOW_START;
  out.torque_nm = to_sinusoids(w.torque_nm(), pr, path + ".torque_nm");
  check_window(pr, path, out.t_start_s, out.t_end_s);
  require_size(pr, path + ".torque_nm", w.torque_nm_size(), dof, false);
  return out;
}

// The delay oneof of a Link or a DelayModel message (same field names) -> DelayModelConfig.
template <typename Msg>
netem::DelayModelConfig to_delay(const Msg& d, const netem::DelayModelConfig& paper, double step_s,
                                 std::uint64_t default_seed) {
  netem::DelayModelConfig c = paper;
  c.seed = d.has_seed() ? d.seed() : default_seed;
  c.min_s = d.has_min_s() ? d.min_s() : step_s;
  c.max_s = d.max_s();
  using K = netem::DelayModelConfig::Kind;
  if (d.has_constant()) {
    c.kind = K::kConstant;
    c.constant_s = d.constant().delay_s();
  } else if (d.has_uniform()) {
    c.kind = K::kUniform;
    c.uniform_lo_s = d.uniform().lo_s();
    c.uniform_hi_s = d.uniform().hi_s();
  } else if (d.has_normal()) {
    c.kind = K::kNormal;
    c.normal_mean_s = d.normal().mean_s();
    c.normal_stddev_s = d.normal().stddev_s();
  } else if (d.has_pareto()) {
    c.kind = K::kPareto;
    c.pareto_scale_s = d.pareto().scale_s();
    c.pareto_shape = d.pareto().shape();
    c.offset_s = d.pareto().offset_s();
  } else if (d.has_paper_jitter()) {
    const pb::PaperJitter& j = d.paper_jitter();
    c.kind = K::kPaperJitter;
    // Unset fields keep this direction's paper value (the proto defaults are the forward ones).
    if (j.has_base_s()) c.base_s = j.base_s();
    if (j.has_amplitude_s()) c.amplitude_s = j.amplitude_s();
    if (j.has_omega_rad_s()) c.omega_rad_s = j.omega_rad_s();
    if (j.has_phase_rad()) c.phase_rad = j.phase_rad();
    if (j.has_noise_mean_s()) c.noise_mean_s = j.noise_mean_s();
    if (j.has_noise_variance_s2()) c.noise_variance_s2 = j.noise_variance_s2();
    if (j.has_hold_s()) c.hold_s = j.hold_s();
  }  // none set: the paper's jitter for this direction
  return c;
}

DirectionConfig to_direction(const pb::Link& l, bool present, const netem::DelayModelConfig& paper,
                             double step_s, std::uint64_t default_seed, const std::string& base_dir,
                             const std::string& path, Problems& pr) {
  DirectionConfig out;
  netem::LinkConfig& c = out.link;
  c.seed = l.has_seed() ? l.seed() : default_seed;
  c.delay = to_delay(l, paper, step_s, c.seed);
  if (!present) return out;
  for (int k = 0; k < l.regimes_size(); ++k) {
    const pb::Regime& r = l.regimes(k);
    netem::RegimeConfig rc;
    rc.delay =
        to_delay(r.delay(), paper, step_s, netem::regime_seed(c.seed, static_cast<std::size_t>(k)));
    rc.mean_dwell_s = r.mean_dwell_s();
    c.regimes.push_back(rc);
  }
  if (l.has_trace_file()) {
    std::string file = l.trace_file();
    if (!file.empty() && file[0] != '/' && !base_dir.empty()) file = base_dir + "/" + file;
    c.trace_source = file;
    try {
      c.trace = netem::load_trace(file);
    } catch (const ConfigError& e) {
      pr.add(path + ".trace_file", l.trace_file(), e.what());
    }
  }
  if (l.loss().has_gilbert_elliott()) {
    const pb::GilbertElliott& g = l.loss().gilbert_elliott();
    c.loss.kind = netem::LossKind::kGilbertElliott;
    c.loss.p_good_to_bad = g.p_good_to_bad();
    c.loss.p_bad_to_good = g.p_bad_to_good();
    c.loss.loss_good = g.loss_good();
    c.loss.loss_bad = g.loss_bad();
  } else if (l.loss().kind_case() == pb::Loss::kBernoulli) {
    c.loss.kind = netem::LossKind::kBernoulli;
    c.loss.probability = l.loss().bernoulli();
  }
  c.duplicate_probability = l.duplicate_probability();
  c.outage.start_s = l.outage().start_s();
  c.outage.duration_s = l.outage().duration_s();
  c.reorder =
      l.reorder() == pb::FIFO ? netem::ReorderMode::kFifo : netem::ReorderMode::kIndependent;
  out.all_traffic = l.scope() == pb::ALL;
  return out;
}

}  // namespace

SideConfig to_side(const pb::Scenario& s, bool master, int dof, Problems& pr) {
  const std::string path = master ? "master" : "slave";
  const bool present = master ? s.has_master() : s.has_slave();
  const pb::Side& in = master ? s.master() : s.slave();
  SideConfig side;
  if (!present) {
    pr.add(path, "", "missing (needs plant, nominal and q0_rad)");
    return side;
  }
  side.plant = to_arm(in.plant(), dof, pr, path + ".plant", in.has_plant());
  side.nominal = to_arm(in.nominal(), dof, pr, path + ".nominal", in.has_nominal());
  side.q0_rad.assign(in.q0_rad().begin(), in.q0_rad().end());
  side.dq0_rad_s.assign(in.dq0_rad_s().begin(), in.dq0_rad_s().end());
  require_size(pr, path + ".q0_rad", in.q0_rad_size(), dof, false);
  require_size(pr, path + ".dq0_rad_s", in.dq0_rad_s_size(), dof, true);
  for (size_t k = 0; k < side.q0_rad.size(); ++k) {
    require_finite(pr, path + ".q0_rad[" + std::to_string(k) + "]", side.q0_rad[k]);
  }
  for (size_t k = 0; k < side.dq0_rad_s.size(); ++k) {
    require_finite(pr, path + ".dq0_rad_s[" + std::to_string(k) + "]", side.dq0_rad_s[k]);
  }
  if (side.dq0_rad_s.empty()) side.dq0_rad_s.assign(static_cast<size_t>(dof), 0.0);
  side.disturbance_nm = to_sinusoids(in.disturbance_nm(), pr, path + ".disturbance_nm");
  require_size(pr, path + ".disturbance_nm", in.disturbance_nm_size(), dof, true);
  const pb::Limits& lim = in.limits();
  side.limits.torque_nm.assign(lim.torque_nm().begin(), lim.torque_nm().end());
  side.limits.velocity_rad_s.assign(lim.velocity_rad_s().begin(), lim.velocity_rad_s().end());
  side.limits.position_min_rad.assign(lim.position_min_rad().begin(), lim.position_min_rad().end());
  side.limits.position_max_rad.assign(lim.position_max_rad().begin(), lim.position_max_rad().end());
  side.limits.wall_stiffness_nm_rad = lim.wall_stiffness_nm_rad();
  side.limits.brake_damping_nms_rad = lim.brake_damping_nms_rad();
  Problems limits;
  side.limits.validate(limits, dof);
  pr.merge(limits, path + ".limits");
  side.aftc = to_aftc(in.aftc());
  side.ftc = to_ftc(in.ftc());
  Problems gains;
  side.aftc.validate(gains);
  pr.merge(gains, path + ".aftc");
  Problems ftc;
  side.ftc.validate(ftc);
  merge_as_written(pr, ftc, path + ".ftc", ftc_name_as_written);
  side.pd = to_pd(in.pd());
  side.wave = to_wave(in.wave());
  side.tdpa = to_tdpa(in.tdpa());
  Problems pd, wave, tdpa;
  side.pd.validate(pd);
  pr.merge(pd, path + ".pd");
  side.wave.validate(wave);
  pr.merge(wave, path + ".wave");
  side.tdpa.validate(tdpa);
  pr.merge(tdpa, path + ".tdpa");
  side.device_gravity_compensation = in.device_gravity_compensation();
  if (!master && side.device_gravity_compensation) {
    pr.add(path + ".device_gravity_compensation", "true",
           "must be false: only the master device compensates its own gravity");
  }
  return side;
}

SimulationConfig to_simulation(const pb::Simulation& sim, Problems& pr) {
  SimulationConfig out;
  out.duration_s = sim.duration_s();
  out.step_s = sim.step_s();
  out.log_period_s = sim.log_period_s();
  out.integrator = sim.integrator() == pb::SEMI_IMPLICIT_EULER ? IntegratorKind::kSemiImplicitEuler
                                                               : IntegratorKind::kRk4;
  pr.require_positive("simulation.duration_s", sim.duration_s());
  pr.require_open("simulation.step_s", sim.step_s(), 0.0, 0.1);
  if (!(sim.log_period_s() >= sim.step_s()) || !std::isfinite(sim.log_period_s())) {
    pr.add("simulation.log_period_s", sim.log_period_s(),
           "must be finite and >= simulation.step_s = " + format_double(sim.step_s()));
  }
  return out;
}

OperatorConfig to_operator(const pb::Operator& op, int dof, Problems& pr) {
  OperatorConfig out;
  for (int k = 0; k < op.torque_size(); ++k) {
    out.torque.push_back(
        to_torque_window(op.torque(k), dof, pr, "operator.torque[" + std::to_string(k) + "]"));
  }
  for (int k = 0; k < op.impedance_size(); ++k) {
    const pb::ImpedanceWindow& w = op.impedance(k);
    const std::string path = "operator.impedance[" + std::to_string(k) + "]";
    ImpedanceWindow iw;
    iw.t_start_s = w.t_start_s();
    iw.t_end_s = w.t_end_s();
    iw.stiffness_nm_rad = w.stiffness_nm_rad();
    iw.damping_nms_rad = w.damping_nms_rad();
    iw.window_time = w.time_base() == pb::WINDOW_START;
    iw.reference_rad = to_sinusoids(w.reference_rad(), pr, path + ".reference_rad");
    check_window(pr, path, iw.t_start_s, iw.t_end_s);
    pr.require_at_least(path + ".stiffness_nm_rad", iw.stiffness_nm_rad, 0.0);
    pr.require_at_least(path + ".damping_nms_rad", iw.damping_nms_rad, 0.0);
    require_size(pr, path + ".reference_rad", w.reference_rad_size(), dof, false);
    out.impedance.push_back(iw);
  }
  if (op.has_console()) {
    const pb::Console& c = op.console();
    ConsoleConfig& cc = out.console;
    cc.enabled = true;
    cc.stiffness_nm_rad = c.stiffness_nm_rad();
    cc.damping_nms_rad = c.damping_nms_rad();
    cc.stale_after_s = c.stale_after_s();
    cc.ramp_s = c.ramp_s();
    cc.max_torque_nm = c.max_torque_nm();
    pr.require_open("operator.console.stiffness_nm_rad", cc.stiffness_nm_rad, 0.0, 1e4);
    if (!(cc.damping_nms_rad >= 0.0 && cc.damping_nms_rad < 1e3))
      pr.add("operator.console.damping_nms_rad", cc.damping_nms_rad, "must be in [0, 1000)");
    // At least two of a console's 100 Hz periods: below that every gap between two inputs
    // would read as a hand that let go.
    if (!(cc.stale_after_s >= 0.02 && cc.stale_after_s < 10.0))
      pr.add("operator.console.stale_after_s", cc.stale_after_s, "must be in [0.02, 10)");
    pr.require_open("operator.console.max_torque_nm", cc.max_torque_nm, 0.0, 1e4);
    pr.require_open("operator.console.ramp_s", cc.ramp_s, 0.0, 1.0);
  }
  return out;
}

EnvironmentConfig to_environment(const pb::Environment& env, int dof, Problems& pr) {
  EnvironmentConfig out;
  for (int k = 0; k < env.passive_size(); ++k) {
    const pb::PassiveContact& c = env.passive(k);
    const std::string path = "environment.passive[" + std::to_string(k) + "]";
    PassiveContactConfig pc{c.t_start_s(), c.t_end_s(), c.mass_kg(), c.damping_ns_m(),
                            c.stiffness_n_m()};
    check_window(pr, path, pc.t_start_s, pc.t_end_s);
    pr.require_at_least(path + ".mass_kg", pc.mass_kg, 0.0);
    pr.require_at_least(path + ".damping_ns_m", pc.damping_ns_m, 0.0);
    pr.require_at_least(path + ".stiffness_n_m", pc.stiffness_n_m, 0.0);
    out.passive.push_back(pc);
  }
  for (int k = 0; k < env.torque_size(); ++k) {
    out.torque.push_back(
        to_torque_window(env.torque(k), dof, pr, "environment.torque[" + std::to_string(k) + "]"));
  }
  return out;
}

NetworkConfig to_network(const pb::Network& net, double step_s, const std::string& base_dir,
                         Problems& pr) {
  NetworkConfig out;
  out.forward =
      to_direction(net.forward(), net.has_forward(), netem::DelayModelConfig::paper_forward(),
                   step_s, 1, base_dir, "network.forward", pr);
  out.backward =
      to_direction(net.backward(), net.has_backward(), netem::DelayModelConfig::paper_backward(),
                   step_s, 2, base_dir, "network.backward", pr);
  out.shared_noise = net.shared_noise();
  if (net.shared_noise()) out.backward.link.delay.seed = out.forward.link.delay.seed;
  out.channel = net.channel() == pb::PACKET ? ChannelSemantics::kPacket : ChannelSemantics::kPaper;
  for (const auto& [dir, name] :
       {std::pair{&out.forward, "network.forward"}, std::pair{&out.backward, "network.backward"}}) {
    Problems lp;
    dir->link.validate(lp);
    merge_as_written(pr, lp, name, link_path_as_written);
  }
  check_channel(out, pr);
  return out;
}

MetricsConfig to_metrics(const pb::Metrics& m, Problems& pr) {
  pr.require_at_least("metrics.late_from_s", m.late_from_s(), 0.0);
  pr.require_positive("metrics.settle_tol_rad", m.settle_tol_rad());
  pr.require_positive("metrics.bound_limit", m.bound_limit());
  return {m.late_from_s(), m.settle_tol_rad(), m.bound_limit()};
}

control::SafetyParams to_safety(const pb::Safety& sf) {
  control::SafetyParams out;
  out.enabled = sf.enabled();
  out.watchdog_age_s = sf.watchdog_age_s();
  out.resume_after_s = sf.resume_after_s();
  out.ramp_s = sf.ramp_s();
  out.max_torque_step_nm = sf.max_torque_step_nm();
  out.hold_kp_nm_rad = sf.hold_kp_nm_rad();
  out.hold_kd_nms_rad = sf.hold_kd_nms_rad();
  out.master_kd_nms_rad = sf.master_kd_nms_rad();
  out.gravity_compensation = sf.gravity_compensation();
  return out;
}

void check_safety(const Scenario& sc, Problems& pr) {
  if (!(sc.safety.watchdog_age_s >= 0.0)) {
    pr.add("safety.watchdog_age_s", sc.safety.watchdog_age_s, "must be >= 0 (0: automatic)");
    return;
  }
  Problems safety;
  safety_for(sc, Side::kSlave).validate(safety);
  pr.merge(safety, "safety");
}

SecurityConfig to_security(const pb::Security& sec, const std::string& source) {
  SecurityConfig out;
  out.enabled = sec.enabled();
  out.dir = sec.dir();
  if (!out.dir.empty() && out.dir.front() != '/') {
    const std::filesystem::path base = std::filesystem::path(source).parent_path();
    out.dir = (base / out.dir).lexically_normal().string();
  }
  return out;
}

}  // namespace teleop::config::detail

// One side's control step (see side_step.hpp).
#include "teleop/side/side_step.hpp"

#include "teleop/scenario/build.hpp"

namespace teleop::side {

template <int N>
void SideStep<N>::configure(const config::Scenario& sc, Side side) {
  using scenario::arm_params;
  side_ = side;
  h_ = sc.simulation.step_s;
  const config::SideConfig& own = config::side_config(sc, side);
  const control::LawParams laws{own.aftc, own.ftc, own.pd, own.wave, own.tdpa};
  // master.device_gravity_compensation: the device carries its own weight (g0 of the nominal
  // model, added in step()); the law and the hold then see the arm without gravity.
  device_arm_ = own.device_gravity_compensation
                    ? std::optional<dynamics::PlanarArm<N>>(arm_params<N>(own.nominal))
                    : std::nullopt;
  dynamics::ArmParams<N> law_arm = arm_params<N>(own.nominal);
  if (device_arm_) law_arm.gravity_mps2 = 0.0;
  ctrl_.configure(sc.controller, laws, law_arm, side, h_, scenario::to_vec<N>(own.q0_rad));
  sup_.configure(config::safety_for(sc, side), own.limits, law_arm, side, h_);
  plant_ = dynamics::Plant<N>(arm_params<N>(own.plant), scenario::disturbance<N>(own),
                              scenario::integrator(sc.simulation.integrator));
  plant_.set_state(scenario::to_vec<N>(own.q0_rad), scenario::to_vec<N>(own.dq0_rad_s));
  op_ = scenario::Operator<N>(sc.op);
  coupling_ = side == Side::kMaster
                  ? scenario::Coupling<N>(sc.op.console, h_, scenario::to_vec<N>(own.q0_rad))
                  : scenario::Coupling<N>();
  console_in_ = scenario::ConsoleInput<N>{};
  env_ = scenario::Environment<N>(sc.environment);
  initial_ = Sample<N>{};
  initial_.q = plant_.q();
  out_ = initial_;
}

namespace {
template <int N>
void put(const Vec<N>& v, recording::Joints& out) noexcept {
  for (int j = 0; j < N; ++j) out[static_cast<std::size_t>(j)] = v(j);
}
}  // namespace

template <int N>
const Sample<N>& SideStep<N>::step(double t, const Sample<N>& remote, double age_s, bool peer_lost,
                                   recording::SideRecord& rec) noexcept {
  in_.q = plant_.q();
  in_.dq = plant_.dq();
  in_.ddq = plant_.ddq();
  in_.q_remote = remote.q;
  in_.dq_remote = remote.dq;
  in_.ddq_remote = remote.ddq;
  in_.wave_remote = remote.wave;
  in_.energy_remote = remote.energy;
  in_.t_remote = remote.t;
  // The operator's coupling first: its emergency stop holds this very step. On the slave the
  // master's latched stop, carried by its samples, holds it the same way.
  Vec<N> f_console = Vec<N>::Zero();
  if (side_ == Side::kMaster) {
    f_console = coupling_.torque(console_in_, plant_.q(), plant_.dq());
    sup_.set_stop(coupling_.stop_latched());
  } else {
    sup_.set_stop(remote.stop);
  }
  sup_.update(ctrl_, in_, age_s, peer_lost, ctrl_out_, tau_);
  // In the safe hold the law does not run: no wave goes out or is taken in (the cumulative
  // energies stay where they are).
  if (sup_.mode() == control::SafetyMode::kHold) {
    ctrl_out_.wave.setZero();
    ctrl_out_.wave_in.setZero();
  }

  if (side_ == Side::kMaster) {
    if (device_arm_) tau_ += device_arm_->gravity(in_.q);  // the device's own; recorded in tau
    ext_ = op_.torque(t, plant_.q(), plant_.dq()) + f_console;
    plant_.step(t, h_, tau_ + ext_, dynamics::Contact{});
  } else {
    const Vec<N> fe_joint = env_.joint_torque(t);
    const dynamics::Contact contact = env_.contact(t, plant_.arm(), plant_.q());
    plant_.step(t, h_, tau_ + fe_joint, contact);
    ext_ = fe_joint + plant_.contact_torque();
  }
  out_.q = in_.q;
  out_.dq = in_.dq;
  out_.ddq = plant_.ddq();  // the acceleration at t
  out_.wave = ctrl_out_.wave;
  out_.energy = ctrl_out_.energy;
  out_.t = t;
  out_.stop = side_ == Side::kMaster && coupling_.stop_latched();
  put<N>(in_.q, rec.q);
  put<N>(in_.dq, rec.dq);
  put<N>(out_.ddq, rec.ddq);
  put<N>(ctrl_out_.e, rec.e);
  put<N>(ctrl_out_.de, rec.de);
  put<N>(ctrl_out_.S, rec.S);
  put<N>(tau_, rec.tau);  // what acted: after the safe hold and the limits
  put<N>(ext_, rec.tau_ext);
  put<N>(ctrl_out_.wave, rec.wave);
  put<N>(ctrl_out_.wave_in, rec.wave_in);
  put<N>(ctrl_out_.energy, rec.energy);
  put<N>(ctrl_out_.energy_obs, rec.energy_obs);
  put<N>(ctrl_out_.energy_diss, rec.energy_diss);
  rec.w_norm = ctrl_.weight_norm();
  rec.mode = static_cast<double>(sup_.mode());
  rec.limits = static_cast<double>(sup_.limit_flags());
  if (coupling_.enabled()) {
    put<N>(console_in_.q_ref, rec.op_in);
    put<N>(coupling_.reference(), rec.q_ref);
    rec.op_flags = static_cast<double>(coupling_.bits());
    rec.op_age = console_in_.received ? console_in_.age_s : NAN;
    rec.op_scale = coupling_.scale();
  }
  return out_;
}

template class SideStep<2>;
template class SideStep<3>;

}  // namespace teleop::side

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
  ctrl_.configure(sc.controller, own.aftc, own.ftc, arm_params<N>(own.nominal), h_);
  sup_.configure(config::safety_for(sc, side), own.limits, arm_params<N>(own.nominal), side, h_);
  plant_ = dynamics::Plant<N>(arm_params<N>(own.plant), scenario::disturbance<N>(own),
                              scenario::integrator(sc.simulation.integrator));
  plant_.set_state(scenario::to_vec<N>(own.q0_rad), scenario::to_vec<N>(own.dq0_rad_s));
  op_ = scenario::Operator<N>(sc.op);
  env_ = scenario::Environment<N>(sc.environment);
  initial_ = Sample<N>{};
  initial_.q = plant_.q();
  r_ = StepResult<N>{};
}

template <int N>
const StepResult<N>& SideStep<N>::step(double t, const Sample<N>& remote, double age_s,
                                       bool peer_lost) noexcept {
  in_.q = plant_.q();
  in_.dq = plant_.dq();
  in_.ddq = plant_.ddq();
  in_.q_remote = remote.q;
  in_.dq_remote = remote.dq;
  in_.ddq_remote = remote.ddq;
  sup_.update(ctrl_, in_, age_s, peer_lost, ctrl_out_, r_.tau);

  if (side_ == Side::kMaster) {
    r_.ext = op_.torque(t, plant_.q(), plant_.dq());
    plant_.step(t, h_, r_.tau + r_.ext, dynamics::Contact{});
  } else {
    const Vec<N> fe_joint = env_.joint_torque(t);
    const dynamics::Contact contact = env_.contact(t, plant_.arm(), plant_.q());
    plant_.step(t, h_, r_.tau + fe_joint, contact);
    r_.ext = fe_joint + plant_.contact_torque();
  }
  r_.out.q = in_.q;
  r_.out.dq = in_.dq;
  r_.out.ddq = plant_.ddq();  // the acceleration at t
  r_.e = ctrl_out_.e;
  r_.de = ctrl_out_.de;
  r_.S = ctrl_out_.S;
  r_.w_norm = ctrl_.weight_norm();
  r_.mode = sup_.mode();
  r_.limit_flags = sup_.limit_flags();
  return r_;
}

template class SideStep<2>;
template class SideStep<3>;

}  // namespace teleop::side

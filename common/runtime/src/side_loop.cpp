// The per-step work of one side (see side_loop.hpp).
#include "teleop/runtime/side_loop.hpp"

#include <algorithm>

#include "teleop/scenario/build.hpp"

namespace teleop::runtime {
using scenario::arm_params;
using scenario::disturbance;

template <int N>
void SideLoop<N>::configure(const config::Scenario& sc, bool master) {
  master_ = master;
  h_ = sc.simulation.step_s;
  const config::SideConfig& own = master ? sc.master : sc.slave;
  const config::SideConfig& other = master ? sc.slave : sc.master;
  ctrl_.configure(sc.controller, own.aftc, own.ftc, arm_params<N>(own.nominal), h_);
  sup_.configure(config::safety_for(sc, master), own.limits, arm_params<N>(own.nominal), master, h_);
  const dynamics::Integrator integ =
      sc.simulation.integrator == config::IntegratorKind::kSemiImplicitEuler
          ? dynamics::Integrator::kSemiImplicitEuler
          : dynamics::Integrator::kRk4;
  plant_ = dynamics::Plant<N>(arm_params<N>(own.plant), disturbance<N>(own), integ);
  plant_.set_state(scenario::to_vec<N>(own.q0_rad), scenario::to_vec<N>(own.dq0_rad_s));
  op_ = scenario::Operator<N>(sc.op);
  env_ = scenario::Environment<N>(sc.environment);
  remote_ = transport::StateSample{};
  remote_.dof = N;
  for (int k = 0; k < N; ++k) remote_.q[k] = other.q0_rad[static_cast<size_t>(k)];  // (q(0), 0, 0)
  have_remote_ = false;
  seq_violations_ = 0;
}

template <int N>
void SideLoop<N>::step(std::int64_t k, std::int64_t now_mono_ns, bool peer_lost,
                       transport::Mailbox<transport::StateSample>& inbox,
                       transport::StateSample& out, StepLog& log) noexcept {
  const double t = static_cast<double>(k) * h_;
  const std::uint64_t prev_seq = remote_.seq;
  const bool fresh = inbox.read(remote_);
  // The controller's own check of what the endpoint promises: each sample once, in order.
  if (fresh && have_remote_ && remote_.seq <= prev_seq) ++seq_violations_;
  have_remote_ = have_remote_ || fresh;

  in_.q = plant_.q();
  in_.dq = plant_.dq();
  in_.ddq = plant_.ddq();
  for (int j = 0; j < N; ++j) {
    in_.q_remote(j) = remote_.q[j];
    in_.dq_remote(j) = remote_.dq[j];
    in_.ddq_remote(j) = remote_.ddq[j];
  }
  // The age of the data in use: its estimated delay plus the time since it arrived. Before the
  // first sample the stand-in is the agreed initial state, as of t = 0.
  const double age =
      have_remote_ ? 1e-9 * static_cast<double>(now_mono_ns - remote_.t_recv_mono_ns +
                                                std::max<std::int64_t>(remote_.delay_est_ns, 0))
                   : t;
  sup_.update(ctrl_, in_, age, peer_lost, out_, tau_);

  Vec<N> ext;
  dynamics::Contact contact;
  if (master_) {
    ext = op_.torque(t, plant_.q(), plant_.dq());
  } else {
    ext = env_.joint_torque(t);
    contact = env_.contact(t, plant_.arm(), plant_.q());
  }
  log.k = k;
  log.t = t;
  for (int j = 0; j < N; ++j) {
    log.q[j] = in_.q(j);
    log.dq[j] = in_.dq(j);
  }
  plant_.step(t, h_, tau_ + ext, contact);

  out.seq = static_cast<std::uint64_t>(k);
  out.echo_t_send_ns = have_remote_ ? remote_.t_send_ns : 0;
  out.echo_t_recv_ns = have_remote_ ? remote_.t_recv_ns : 0;
  out.flags = 0;
  out.dof = N;
  for (int j = 0; j < N; ++j) {
    out.q[j] = in_.q(j);
    out.dq[j] = in_.dq(j);
    out.ddq[j] = plant_.ddq()(j);  // the acceleration at t, as teleop-sim sends it
    out.tau[j] = tau_(j);
    log.e[j] = out_.e(j);
    log.de[j] = out_.de(j);
    log.S[j] = out_.S(j);
    log.F[j] = tau_(j);  // what acted: after the safe hold and the limits
    log.ext[j] = ext(j) + plant_.contact_torque()(j);
  }
  log.remote_seq = remote_.seq;
  log.remote_writer_sn = remote_.writer_sn;
  log.remote_t_send_ns = remote_.t_send_ns;
  log.remote_t_recv_ns = remote_.t_recv_ns;
  log.delay_est_ns = remote_.delay_est_ns;
  log.offset_est_ns = remote_.offset_est_ns;
  log.have_remote = have_remote_;
  log.new_remote = fresh;
  log.w_norm = ctrl_.weight_norm();
  log.age_s = age;
  log.mode = sup_.mode();
  log.limit_flags = sup_.limit_flags();
}

template class SideLoop<2>;
template class SideLoop<3>;

}  // namespace teleop::runtime

// The runtime's wrapper of the per-side step (see side_loop.hpp).
#include "teleop/runtime/side_loop.hpp"

#include <algorithm>

#include "teleop/scenario/build.hpp"

namespace teleop::runtime {

template <int N>
void SideLoop<N>::configure(const config::Scenario& sc, Side side) {
  side_.configure(sc, side);
  // The other side's agreed initial state, (q(0), 0, 0), as of t = 0.
  remote_state_ = side::Sample<N>{};
  remote_state_.q = scenario::to_vec<N>(config::side_config(sc, other(side)).q0_rad);
  remote_ = transport::StateSample{};
  remote_.dof = N;
  have_remote_ = false;
  seq_violations_ = 0;
}

template <int N>
void SideLoop<N>::step(std::int64_t k, std::int64_t now_mono_ns, bool peer_lost,
                       Mailbox<transport::StateSample>& inbox,
                       transport::StateSample& out, StepLog& log) noexcept {
  const double t = static_cast<double>(k) * side_.step_s();
  const std::uint64_t prev_seq = remote_.seq;
  const bool fresh = inbox.read(remote_);
  // The controller's own check of what the endpoint promises: each sample once, in order.
  if (fresh && have_remote_ && remote_.seq <= prev_seq) ++seq_violations_;
  have_remote_ = have_remote_ || fresh;
  if (fresh) {
    for (int j = 0; j < N; ++j) {
      remote_state_.q(j) = remote_.q[j];
      remote_state_.dq(j) = remote_.dq[j];
      remote_state_.ddq(j) = remote_.ddq[j];
    }
  }
  // The age of the data in use: its estimated delay plus the time since it arrived. Before the
  // first sample the stand-in is the agreed initial state, as of t = 0.
  const double age =
      have_remote_ ? 1e-9 * static_cast<double>(now_mono_ns - remote_.t_recv_mono_ns +
                                                std::max<std::int64_t>(remote_.delay_est_ns, 0))
                   : t;
  const side::StepResult<N>& r = side_.step(t, remote_state_, age, peer_lost);

  out.seq = static_cast<std::uint64_t>(k);
  out.echo_t_send_ns = have_remote_ ? remote_.t_send_ns : 0;
  out.echo_t_recv_ns = have_remote_ ? remote_.t_recv_ns : 0;
  // The supervisor's mode on the wire, for observers (teleop-monitor); the peer ignores it.
  out.flags = r.mode == control::SafetyMode::kHold     ? transport::kFlagSafeHold
              : r.mode == control::SafetyMode::kResume ? transport::kFlagResuming
                                                       : 0u;
  out.dof = N;
  log.k = k;
  log.t = t;
  for (int j = 0; j < N; ++j) {
    out.q[j] = r.out.q(j);
    out.dq[j] = r.out.dq(j);
    out.ddq[j] = r.out.ddq(j);
    out.tau[j] = r.tau(j);
    log.q[j] = r.out.q(j);
    log.dq[j] = r.out.dq(j);
    log.e[j] = r.e(j);
    log.de[j] = r.de(j);
    log.S[j] = r.S(j);
    log.F[j] = r.tau(j);  // what acted: after the safe hold and the limits
    log.ext[j] = r.ext(j);
  }
  log.remote_seq = remote_.seq;
  log.remote_writer_sn = remote_.writer_sn;
  log.remote_t_send_ns = remote_.t_send_ns;
  log.remote_t_recv_ns = remote_.t_recv_ns;
  log.delay_est_ns = remote_.delay_est_ns;
  log.offset_est_ns = remote_.offset_est_ns;
  log.have_remote = have_remote_;
  log.new_remote = fresh;
  log.w_norm = r.w_norm;
  log.age_s = age;
  log.held_s = have_remote_ ? 1e-9 * static_cast<double>(now_mono_ns - remote_.t_recv_mono_ns) : 0.0;
  log.mode = r.mode;
  log.limit_flags = r.limit_flags;
}

template class SideLoop<2>;
template class SideLoop<3>;

}  // namespace teleop::runtime

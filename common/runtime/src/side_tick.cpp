// The control thread's tick (see side_tick.hpp).
#include "teleop/runtime/side_tick.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>

#include "teleop/scenario/build.hpp"

namespace teleop::runtime {

template <int N>
void SideTick<N>::configure(const config::Scenario& sc, Side side) {
  step_.configure(sc, side);
  limits_ = transport::SampleLimits{};
  limits_.dof = N;
  // The other side's agreed initial state, (q(0), 0, 0), as of t = 0.
  remote_state_ = side::Sample<N>{};
  remote_state_.q = scenario::to_vec<N>(config::side_config(sc, other(side)).q0_rad);
  remote_ = transport::StateSample{};
  remote_.dof = N;
  out_ = transport::StateSample{};
  have_remote_ = false;
  op_ = transport::OperatorSample{};
  console_in_ = scenario::ConsoleInput<N>{};
  misses_ = log_dropped_ = unpublished_ = seq_violations_ = 0;
}

template <int N>
void SideTick<N>::read_remote(std::int64_t now_ns) noexcept {
  const std::uint64_t prev_seq = remote_.seq;
  fresh_ = io_.inbox->read(remote_);
  // The controller's own check of what the endpoint promises: each sample once, in order.
  if (fresh_ && have_remote_ && remote_.seq <= prev_seq) ++seq_violations_;
  have_remote_ = have_remote_ || fresh_;
  if (fresh_) {
    for (int j = 0; j < N; ++j) {
      remote_state_.q(j) = remote_.q[j];
      remote_state_.dq(j) = remote_.dq[j];
      remote_state_.ddq(j) = remote_.ddq[j];
      remote_state_.wave(j) = remote_.wave[j];
      remote_state_.energy(j) = remote_.energy[j];
    }
    remote_state_.t = static_cast<double>(remote_.seq) * step_.step_s();
    remote_state_.stop = (remote_.flags & transport::kFlagEmergencyStop) != 0;
  }
  // The watchdog's age of the data in use: its estimated delay plus the time since it arrived.
  // Before the first sample the stand-in is the agreed initial state, as of t = 0.
  log_.held_s = have_remote_ ? 1e-9 * static_cast<double>(now_ns - remote_.t_recv_mono_ns) : 0.0;
  age_ = have_remote_
             ? log_.held_s +
                   1e-9 * static_cast<double>(std::max<std::int64_t>(remote_.delay_est_ns, 0))
             : static_cast<double>(log_.k) * step_.step_s();
}

// The console's newest input and its age (monotonic, since it arrived), for the step.
template <int N>
void SideTick<N>::read_console(std::int64_t now_ns) noexcept {
  if (!io_.console) return;
  if (io_.console->read(op_)) {
    console_in_.received = true;
    for (int j = 0; j < N; ++j) console_in_.q_ref(j) = op_.q_ref[j];
    console_in_.engaged = (op_.flags & transport::kInputEngaged) != 0;
    console_in_.stop = (op_.flags & transport::kInputStop) != 0;
  }
  if (console_in_.received)
    console_in_.age_s = 1e-9 * static_cast<double>(now_ns - op_.t_recv_mono_ns);
  step_.set_console_input(console_in_);
}

template <int N>
void SideTick<N>::fill_sample(std::int64_t k, const side::Sample<N>& s) noexcept {
  out_.seq = static_cast<std::uint64_t>(k);
  out_.echo_t_send_ns = have_remote_ ? remote_.t_send_ns : 0;
  out_.echo_t_recv_ns = have_remote_ ? remote_.t_recv_ns : 0;
  // The supervisor's mode on the wire, for observers (teleop-monitor); the peer ignores it.
  const control::SafetyMode mode = step_.supervisor().mode();
  out_.flags = mode == control::SafetyMode::kHold     ? transport::kFlagSafeHold
               : mode == control::SafetyMode::kResume ? transport::kFlagResuming
                                                      : 0u;
  // The operator's state: the slave holds on the stop; observers show all three.
  const scenario::Coupling<N>& c = step_.coupling();
  if (c.stop_latched()) out_.flags |= transport::kFlagEmergencyStop;
  if (c.active()) out_.flags |= transport::kFlagEngaged;
  if (c.stale()) out_.flags |= transport::kFlagInputStale;
  out_.op_echo_t_send_ns = console_in_.received ? op_.t_send_ns : 0;
  out_.dof = N;
  for (int j = 0; j < N; ++j) {
    out_.q[j] = s.q(j);
    out_.dq[j] = s.dq(j);
    out_.ddq[j] = s.ddq(j);
    out_.tau[j] = log_.rec.tau[static_cast<std::size_t>(j)];
    out_.tau_ext[j] = log_.rec.tau_ext[static_cast<std::size_t>(j)];
    out_.wave[j] = s.wave(j);
    out_.energy[j] = s.energy(j);
  }
}

template <int N>
TickStatus SideTick<N>::update(std::int64_t k, std::int64_t deadline_ns, std::int64_t now_ns,
                               bool peer_lost) noexcept {
  const std::int64_t lateness = now_ns - deadline_ns;
  if (lateness > period_ns_) ++misses_;
  log_.k = k;
  log_.wake_mono_ns = now_ns;
  read_remote(now_ns);
  read_console(now_ns);
  recording::SideRecord& rec = log_.rec;
  const side::Sample<N>& s =
      step_.step(static_cast<double>(k) * step_.step_s(), remote_state_, age_, peer_lost, rec);
  rec.delay_est = have_remote_ ? 1e-9 * static_cast<double>(remote_.delay_est_ns) : NAN;
  rec.offset_est = 1e-9 * static_cast<double>(remote_.offset_est_ns);
  rec.lateness = 1e-9 * static_cast<double>(lateness);
  rec.remote_seq = have_remote_ ? static_cast<double>(remote_.seq) : -1.0;
  log_.remote_writer_sn = remote_.writer_sn;
  log_.have_remote = have_remote_;
  log_.new_remote = fresh_;

  fill_sample(k, s);
  // A faulted side sends nothing more (its state may be absurd or not finite; the peer's
  // watchdog holds it), and no sample goes out that the receiver's checks would reject.
  if (step_.faulted() || transport::check_values(out_, limits_) != transport::Reject::kNone) {
    ++unpublished_;
  } else if (io_.pub_q->push(out_)) {
    sem_post(io_.pub_sem);
  }
  if (!io_.log_q->push(log_)) ++log_dropped_;
  return step_.faulted() ? TickStatus::kFault : TickStatus::kOk;
}

RealtimeSetup make_realtime(int priority) noexcept {
  RealtimeSetup r;
  r.tried = true;
  sched_param sp{};
  sp.sched_priority = priority;
  r.fifo_error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) r.mlock_error = errno;
  return r;
}

template class SideTick<2>;
template class SideTick<3>;

}  // namespace teleop::runtime

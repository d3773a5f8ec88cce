// Received-sample checks: finite, right DOF, plausible magnitudes, newer seq, sane timestamps.
#include "teleop/transport/sample.hpp"

#include <cmath>

namespace teleop::transport {

const char* to_string(Reject r) noexcept {
  switch (r) {
    case Reject::kNone:
      return "accepted";
    case Reject::kNotFinite:
      return "not_finite";
    case Reject::kWrongDof:
      return "wrong_dof";
    case Reject::kMagnitude:
      return "magnitude";
    case Reject::kOldSeq:
      return "old_seq";
    case Reject::kTime:
      return "timestamp";
    case Reject::kSeqAhead:
      return "seq_ahead";
    case Reject::kForeignWriter:
      return "foreign_writer";
    case Reject::kBeforeSession:
      return "before_session";
  }
  return "unknown";
}

namespace {
bool within(const std::array<double, kMaxJoints>& v, std::uint32_t dof, double limit,
            bool& finite) noexcept {
  for (std::uint32_t k = 0; k < dof; ++k) {
    if (!std::isfinite(v[k])) {
      finite = false;
      return false;
    }
    if (std::abs(v[k]) > limit) return false;
  }
  return true;
}
}  // namespace

Reject check_values(const StateSample& s, const SampleLimits& lim) noexcept {
  if (s.dof != lim.dof) return Reject::kWrongDof;
  bool finite = true;
  const bool ok = within(s.q, s.dof, lim.max_abs_q_rad, finite) &&
                  within(s.dq, s.dof, lim.max_abs_dq_rad_s, finite) &&
                  within(s.ddq, s.dof, lim.max_abs_ddq_rad_s2, finite) &&
                  within(s.tau, s.dof, lim.max_abs_tau_nm, finite) &&
                  within(s.wave, s.dof, lim.max_abs_wave, finite) &&
                  within(s.energy, s.dof, lim.max_abs_energy_j, finite) &&
                  within(s.tau_ext, s.dof, lim.max_abs_tau_ext_nm, finite);
  if (!finite) return Reject::kNotFinite;
  return ok ? Reject::kNone : Reject::kMagnitude;
}

Reject check_sample(const StateSample& s, const SampleLimits& lim, bool have_last,
                    std::uint64_t last_seq, std::int64_t clock_offset_ns,
                    std::uint64_t max_seq) noexcept {
  if (const Reject v = check_values(s, lim); v != Reject::kNone) return v;
  if (s.seq > max_seq) return Reject::kSeqAhead;
  if (have_last && s.seq <= last_seq) return Reject::kOldSeq;
  // The sender's stamp in our clock: t_send - offset (offset = remote - local).
  const std::int64_t age = s.t_recv_ns - (s.t_send_ns - clock_offset_ns);
  if (age < -lim.max_future_ns || age > lim.max_age_ns) return Reject::kTime;
  return Reject::kNone;
}

std::int64_t max_plausible_seq(std::int64_t now_mono_ns, std::int64_t start_mono_ns,
                               std::int64_t period_ns, std::int64_t max_future_ns) noexcept {
  if (period_ns <= 0) return INT64_MAX;
  // Floor division: before step 0 the current step is negative.
  const std::int64_t d = now_mono_ns - start_mono_ns + max_future_ns;
  const std::int64_t k = d >= 0 ? d / period_ns : -((-d + period_ns - 1) / period_ns);
  return k < 0 ? -1 : k;
}

}  // namespace teleop::transport

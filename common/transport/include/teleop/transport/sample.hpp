// A side's state sample as plain data (the IDL type teleop::JointState appears only in
// endpoint.cpp), the receiver's stamps, and the checks every received sample passes.
#pragma once

#include <array>
#include <cstdint>

namespace teleop::transport {

inline constexpr int kMaxJoints = 8;  // the IDL arrays' size

struct StateSample {
  std::uint64_t seq = 0;
  std::int64_t t_send_ns = 0;       ///< sender's CLOCK_REALTIME (plus any injected offset)
  std::int64_t echo_t_send_ns = 0;  ///< t_send_ns of the last sample the sender received
  std::int64_t echo_t_recv_ns = 0;  ///< when the sender received it (sender's clock)
  std::uint32_t flags = 0;
  std::uint32_t dof = 0;
  std::array<double, kMaxJoints> q{}, dq{}, ddq{}, tau{};
  // Receiver-side stamps (not on the wire):
  std::int64_t t_recv_ns = 0;      ///< receiver's CLOCK_REALTIME at take()
  std::int64_t t_recv_mono_ns = 0; ///< receiver's CLOCK_MONOTONIC at take() (the watchdog's)
  std::uint64_t writer_sn = 0;     ///< RTPS sequence number (joins the shim's ground truth)
  std::int64_t delay_est_ns = 0;   ///< dT_hat = t_recv - t_send - offset_est
  std::int64_t offset_est_ns = 0;  ///< the clock-offset estimate used for it
};

/// Why a received sample was rejected.
enum class Reject : std::uint8_t { kNone, kNotFinite, kWrongDof, kMagnitude, kOldSeq, kTime };
inline constexpr int kRejectKinds = 6;
const char* to_string(Reject r) noexcept;

/// Limits of a plausible sample.
struct SampleLimits {
  std::uint32_t dof = 2;
  double max_abs_q_rad = 1e3;  ///< an arm that wound up a thousand radians is garbage
  double max_abs_dq_rad_s = 1e4;
  double max_abs_ddq_rad_s2 = 1e6;
  double max_abs_tau_nm = 1e6;
  std::int64_t max_future_ns = 10'000'000'000;  ///< t_send more than this ahead of t_recv
  std::int64_t max_age_ns = 60'000'000'000;     ///< or older than this (after clock offset)
};

/// Checks a sample against the limits and the newest accepted sequence number (`last_seq`,
/// `have_last` false before the first). noexcept; the DDS listener calls it for every sample.
Reject check_sample(const StateSample& s, const SampleLimits& limits, bool have_last,
                    std::uint64_t last_seq, std::int64_t clock_offset_ns) noexcept;

}  // namespace teleop::transport

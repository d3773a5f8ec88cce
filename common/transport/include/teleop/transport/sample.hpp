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
  std::array<double, kMaxJoints> wave{}, energy{};  ///< the law's own (0 for AFTC, FTC, P+d)
  /// For observers, about the sender's incoming direction since it started (Endpoint::publish
  /// fills them): samples its link dropped (never arrived), samples its reader accepted.
  std::uint64_t in_dropped = 0, in_accepted = 0;
  /// The external torque that acted: the operator's F_h on the master, F_e on the slave [N m].
  std::array<double, kMaxJoints> tau_ext{};
  /// Master: t_send_ns of the operator input in use (0: none), for the input-to-motion latency.
  std::int64_t op_echo_t_send_ns = 0;
  // Receiver-side stamps (not on the wire):
  std::int64_t t_recv_ns = 0;       ///< receiver's CLOCK_REALTIME at take()
  std::int64_t t_recv_mono_ns = 0;  ///< receiver's CLOCK_MONOTONIC at take() (the watchdog's)
  std::uint64_t writer_sn = 0;      ///< RTPS sequence number (joins the shim's ground truth)
  std::int64_t delay_est_ns =
      0;  ///< delay_est = t_recv - t_send + offset_est (offset: remote - local)
  std::int64_t offset_est_ns = 0;  ///< the clock-offset estimate used for it
};

/// Status flags of a sample (the IDL's kFlag* constants; endpoint.cpp checks they agree).
inline constexpr std::uint32_t kFlagSafeHold = 1;
/// The sender's last sample: it is stopping (SIGINT, SIGTERM) and its writer goes next.
inline constexpr std::uint32_t kFlagShuttingDown = 2;
/// The sender is leaving a safe hold (its supervisor's resume phase).
inline constexpr std::uint32_t kFlagResuming = 4;
/// Master: the operator's emergency stop is latched; a slave holds while its input carries it.
inline constexpr std::uint32_t kFlagEmergencyStop = 8;
/// Master: the operator's coupling acts (engaged, input fresh, not stopped).
inline constexpr std::uint32_t kFlagEngaged = 16;
/// Master: a console is configured and its input is stale (none for stale_after_s).
inline constexpr std::uint32_t kFlagInputStale = 32;

/// The operator's input from a console (topic teleop_operator), as plain data.
struct OperatorSample {
  std::uint64_t seq = 0;
  std::int64_t t_send_ns = 0;  ///< console's CLOCK_REALTIME
  std::uint32_t flags = 0;     ///< kInputEngaged | kInputStop
  std::uint32_t dof = 0;
  std::array<double, kMaxJoints> q_ref{};  ///< joint reference [rad]
  // Receiver-side stamps (not on the wire):
  std::int64_t t_recv_ns = 0;
  std::int64_t t_recv_mono_ns = 0;
};
inline constexpr std::uint32_t kInputEngaged = 1;
inline constexpr std::uint32_t kInputStop = 2;

/// Why a received sample was rejected. The first two are decided by who wrote it, before any
/// check that keeps state; the rest by check_sample().
enum class Reject : std::uint8_t {
  kNone,
  kNotFinite,
  kWrongDof,
  kMagnitude,
  kOldSeq,
  kTime,
  kSeqAhead,       ///< seq beyond the session clock's current step plus the allowed clock error
  kForeignWriter,  ///< not the writer of the peer this side completed the handshake with
  kBeforeSession,  ///< arrived before the handshake named a peer
};
inline constexpr int kRejectKinds = 9;
const char* to_string(Reject r) noexcept;

/// Limits of a plausible sample.
struct SampleLimits {
  std::uint32_t dof = 2;
  double max_abs_q_rad = 1e3;  ///< an arm that wound up a thousand radians is garbage
  double max_abs_dq_rad_s = 1e4;
  double max_abs_ddq_rad_s2 = 1e6;
  double max_abs_tau_nm = 1e6;
  double max_abs_wave = 1e6;
  double max_abs_energy_j = 1e12;
  double max_abs_tau_ext_nm = 1e6;
  std::int64_t max_future_ns = 10'000'000'000;  ///< t_send more than this ahead of t_recv
  std::int64_t max_age_ns = 60'000'000'000;     ///< or older than this (after clock offset)
};

/// The values' part of check_sample: dof, finite, within the limits. The sender checks its own
/// samples with it, so that it never puts on the wire what the receiver would reject.
Reject check_values(const StateSample& s, const SampleLimits& limits) noexcept;

/// Checks a sample against the limits, the newest accepted sequence number of its writer
/// (`last_seq`, `have_last` false before the first) and the largest step the session clock
/// allows (`max_seq`: the current step plus the allowed clock error; seq is the global step
/// index). A rejected sample never moves `last_seq`. noexcept; the DDS listener calls it for
/// every sample of the pinned writer.
Reject check_sample(const StateSample& s, const SampleLimits& limits, bool have_last,
                    std::uint64_t last_seq, std::int64_t clock_offset_ns,
                    std::uint64_t max_seq = UINT64_MAX) noexcept;

/// The largest plausible seq at `now_mono_ns` of a session whose step 0 was at `start_mono_ns`:
/// the current step plus `max_future_ns` of clock error; -1 (every seq is ahead) when even that is
/// before step 0.
std::int64_t max_plausible_seq(std::int64_t now_mono_ns, std::int64_t start_mono_ns,
                               std::int64_t period_ns, std::int64_t max_future_ns) noexcept;

}  // namespace teleop::transport

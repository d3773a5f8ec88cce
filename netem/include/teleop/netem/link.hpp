// A seeded per-datagram link model: delay (one model, Markov regimes or a trace), loss,
// duplication, an outage window and the reorder switch, shared by the shim and the simulator.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "teleop/core/validation.hpp"
#include "teleop/netem/delay_model.hpp"

namespace teleop::netem {

/// How due times relate to each other.
enum class ReorderMode {
  /// A due time is never earlier than the previous delivered datagram's (like tc netem with
  /// `rate`): due = max(t + delay, previous due), so the link never reorders.
  kFifo,
  /// Every datagram has its own due time t + delay, so a jittering delay reorders (the default).
  kIndependent,
};

/// Which loss model applies.
enum class LossKind { kNone, kBernoulli, kGilbertElliott };

/// Random loss. All probabilities are per datagram, in [0, 1].
///
/// Gilbert-Elliott: a two-state Markov chain (good, bad) that starts in good. Datagram n is
/// dropped with probability loss_good or loss_bad according to the chain's state when it arrives;
/// then the chain moves (good -> bad with p_good_to_bad, bad -> good with p_bad_to_good) for the
/// next datagram. The chain advances once per datagram whatever the outcome (also for datagrams
/// dropped by an outage or a trace). Stationary state: pi_bad = p_gb / (p_gb + p_bg), loss rate
/// pi_good loss_good + pi_bad loss_bad; with loss_good = 0 and loss_bad = 1 the loss bursts have
/// mean length 1 / p_bad_to_good.
struct LossConfig {
  LossKind kind = LossKind::kNone;
  double probability = 0.0;    ///< kBernoulli: P(drop) per datagram
  double p_good_to_bad = 0.0;  ///< kGilbertElliott: P(good -> bad) per datagram
  double p_bad_to_good = 1.0;  ///< kGilbertElliott: P(bad -> good) per datagram
  double loss_good = 0.0;      ///< kGilbertElliott: P(drop) in the good state
  double loss_bad = 1.0;       ///< kGilbertElliott: P(drop) in the bad state

  /// Records every probability that is not finite and in [0, 1] (all of them, whatever the kind)
  /// and an unknown kind; paths "probability", "p_good_to_bad", ... Not real-time safe.
  void validate(Problems& problems) const;
};

/// A window in which the link drops everything: start_s <= t < start_s + duration_s, with t in
/// seconds since the link's epoch. duration_s = 0 means no outage.
struct OutageConfig {
  double start_s = 0.0;     ///< [s], >= 0 and finite
  double duration_s = 0.0;  ///< [s], >= 0 and finite; 0 = none

  /// Paths "start_s", "duration_s". Not real-time safe.
  void validate(Problems& problems) const;
  /// True when t_s is inside the window. Real-time safe.
  bool contains(double t_s) const noexcept {
    return duration_s > 0.0 && t_s >= start_s && t_s < start_s + duration_s;
  }
};

/// One delay regime of a Markov-switching link: its delay model and its mean dwell time.
struct RegimeConfig {
  DelayModelConfig delay;
  double mean_dwell_s = 1.0;  ///< [s], > 0 and finite; dwell times are exponential with this mean
};

/// One row of a delay trace: from t_send_s on (until the next row) datagrams get delay_s, or are
/// dropped when drop is set (delay_s is then unused; load_trace() stores 0).
struct TraceRow {
  double t_send_s = 0.0;  ///< [s] since the link's epoch
  double delay_s = 0.0;   ///< [s], >= 0 and finite unless drop
  bool drop = false;
  std::size_t line = 0;  ///< the row's line in its file (load_trace()), for messages; 0: none
};

/// Everything about one direction of a link.
///
/// The delay source is, in order: `trace` when non-empty, else `regimes` when non-empty, else
/// `delay`. Only the selected source is validated (a trace and regimes together are an error).
struct LinkConfig {
  /// The delay model, unless regimes or a trace are given.
  DelayModelConfig delay;
  /// Non-empty: Markov switching between these delay models. The link starts in regime 0 at
  /// t = 0 (and stays there for t < 0); regime r lasts an exponential time with mean
  /// regimes[r].mean_dwell_s; on a switch the next regime is chosen uniformly among the others.
  /// The schedule is a deterministic function of `seed` and time only (counter-based random
  /// numbers indexed by the switch number), not of the datagrams. One regime: never switches.
  std::vector<RegimeConfig> regimes;
  /// Non-empty: replay. A datagram at time t gets the row with the largest t_send_s <= t (before
  /// the first row: the first row); a drop row drops it. t_send_s must be non-decreasing.
  std::vector<TraceRow> trace;
  /// Where the trace came from (a file name), for messages only.
  std::string trace_source;
  LossConfig loss;
  /// P(a second copy) per delivered datagram, in [0, 1]; the copy has the same due time.
  double duplicate_probability = 0.0;
  OutageConfig outage;
  ReorderMode reorder = ReorderMode::kIndependent;
  /// Seed of the loss, Gilbert-Elliott transition, duplication and regime-switching streams
  /// (each its own stream derived from this seed). The delay models keep their own seeds
  /// (delay.seed, regimes[k].delay.seed); reseed() sets them all from one seed.
  std::uint64_t seed = 1;

  /// Records every problem at once, with paths like "delay.max_s", "regimes[1].mean_dwell_s",
  /// "regimes[0].delay.min_s", "trace[3].delay_s", "loss.probability", "duplicate_probability",
  /// "outage.duration_s", "reorder". Not real-time safe (allocates).
  void validate(Problems& problems) const;
};

/// The noise seed of regime `k` derived from a link's seed: distinct per regime and unrelated to
/// the link's other streams and to another link seed's regimes (a splitmix64 counter of the link
/// seed). The scenario loader's default for a regime without a seed.
std::uint64_t regime_seed(std::uint64_t link_seed, std::size_t k) noexcept;

/// Makes every random stream of `link` follow `seed`: the link's own (loss, Gilbert-Elliott,
/// duplication, regime switching), each regime's delay noise (regime_seed(seed, k)) and the delay
/// model's noise, which takes `delay_seed` (normally `seed`; another link's seed shares that
/// link's noise). Seeds given in the configuration are replaced. Not real-time safe.
void reseed(LinkConfig& link, std::uint64_t seed, std::uint64_t delay_seed);

/// The largest delay a link can produce [s] (for sizing buffers).
inline double max_delay_s(const LinkConfig& l) {
  if (!l.trace.empty()) {
    double m = 0.0;
    for (const TraceRow& r : l.trace) m = std::max(m, r.drop ? 0.0 : r.delay_s);
    return m;
  }
  if (!l.regimes.empty()) {
    double m = 0.0;
    for (const RegimeConfig& r : l.regimes) m = std::max(m, r.delay.max_s);
    return m;
  }
  return l.delay.max_s;
}

/// The largest transport delay a delay model can give [s]: its own bound where it has one (a
/// constant, the uniform's upper end, the paper's jitter without noise), else the clamp max_s.
inline double delay_bound_s(const DelayModelConfig& d) {
  using K = DelayModelConfig::Kind;
  double b = d.max_s;
  if (d.kind == K::kConstant) b = d.constant_s;
  if (d.kind == K::kUniform) b = d.uniform_hi_s;
  if (d.kind == K::kPaperJitter && d.noise_variance_s2 == 0.0)
    b = d.base_s + d.amplitude_s + d.noise_mean_s;
  return std::min(std::max(b, d.min_s), d.max_s);
}

/// The largest transport delay of a link [s] (the stability conditions' delay bound): a trace's
/// largest delay, the largest of its regimes' bounds, or its delay model's.
inline double delay_bound_s(const LinkConfig& l) {
  if (!l.trace.empty()) return max_delay_s(l);
  if (!l.regimes.empty()) {
    double m = 0.0;
    for (const RegimeConfig& r : l.regimes) m = std::max(m, delay_bound_s(r.delay));
    return m;
  }
  return delay_bound_s(l.delay);
}

/// The probability with which one delay of a model without a bound of its own (normal, Pareto,
/// the paper's jitter with noise) may exceed watchdog_delay_bound(): 1 - 0.999.
inline constexpr double kWatchdogDelayQuantile = 0.999;

/// A link's delay bound as the automatic watchdog derives it, and how.
struct WatchdogDelayBound {
  double s = 0.0;   ///< [s]
  std::string how;  ///< e.g. "uniform upper end 0.2 s", "99.9 % quantile of the normal ..."
};

/// The delay the automatic watchdog allows for on a link [s]: its largest possible delay where it
/// has one (a trace's largest delay, a constant, the uniform's upper end, the paper's jitter
/// without noise), the kWatchdogDelayQuantile quantile where it has none (normal: mean + z sd;
/// Pareto: offset + scale (1 - q)^(-1/shape); the paper's jitter: base + amplitude + noise mean
/// + z sd, with z = 3.09 the standard normal's quantile), clamped to [min_s, max_s]; the largest
/// over Markov regimes. Not real-time safe (allocates the text).
WatchdogDelayBound watchdog_delay_bound(const LinkConfig& l);

/// "fifo", "independent"; "unknown" for an invalid value.
const char* to_string(ReorderMode mode) noexcept;
/// Inverse of to_string(ReorderMode); std::nullopt for an unknown name.
std::optional<ReorderMode> reorder_mode_from_string(std::string_view name) noexcept;
/// "none", "bernoulli", "gilbert_elliott"; "unknown" for an invalid value.
const char* to_string(LossKind kind) noexcept;
/// Inverse of to_string(LossKind); std::nullopt for an unknown name.
std::optional<LossKind> loss_kind_from_string(std::string_view name) noexcept;

/// Reads a trace CSV. Each line is `t_send_s,delay_s` or `t_send_s,drop` (seconds; spaces around
/// fields and a trailing '\r' are ignored); the first non-comment line may be the header
/// `t_send_s,delay_s`; lines starting with '#' and blank lines are skipped. t_send_s must be
/// finite and non-decreasing, delay_s >= 0 and finite, and there must be at least one row.
/// Each row keeps its line number (TraceRow::line). Throws teleop::ConfigError naming the file and
/// the line number of the first bad line, e.g. "trace.csv:7: expected t_send_s,delay_s or
/// t_send_s,drop, got 'x,y'", or "trace.csv: cannot open" for a missing file. Not real-time safe.
std::vector<TraceRow> load_trace(const std::string& path);

/// Writes rows in the format load_trace() reads (a header line, then one row per line with the
/// shortest text that reads back to the same double), so a run's measured per-packet delays can
/// be replayed exactly. Throws std::invalid_argument naming the first row load_trace() would
/// reject (nothing is written then) and std::runtime_error when the file cannot be written.
/// Not real-time safe.
void save_trace(const std::string& path, const std::vector<TraceRow>& rows);

/// Why a datagram was not delivered.
enum class DropReason : std::uint8_t {
  kNone,    ///< delivered
  kLoss,    ///< the Bernoulli or Gilbert-Elliott loss model
  kOutage,  ///< inside the outage window
  kTrace,   ///< a drop row of the trace
};

/// "none", "loss", "outage", "trace"; "unknown" for an invalid value.
const char* to_string(DropReason reason) noexcept;

/// The fate of one datagram.
struct Decision {
  DropReason drop = DropReason::kNone;  ///< kNone: delivered
  double due_s = 0.0;      ///< [s] absolute due time (time base of t_s); t_s when dropped
  double delay_s = 0.0;    ///< [s] due_s - t_s (includes the fifo hold); 0 when dropped
  bool duplicate = false;  ///< deliver a second copy at due_s too; false when dropped
};

/// A link: the per-datagram decision sequence of one direction.
///
/// Configure (constructor: validates, builds every delay model, may allocate and throw), then
/// decide() per datagram (real-time safe). Not thread-safe: one caller at a time (the shim holds
/// a lock). Two links with the same config give the same decision sequence for the same
/// (index, t_s) inputs, which is how the simulator and the shim agree.
///
/// Within one datagram the drop reasons take precedence in this order: outage, trace, loss. Every
/// random draw is indexed by the datagram index (loss, duplication) or the switch number
/// (regimes), so the reason for a drop does not shift any later draw.
class Link {
 public:
  /// Validates `config` (throws teleop::ConfigError listing every problem, each line prefixed
  /// with "link") and builds the delay models. Not real-time safe.
  explicit Link(const LinkConfig& config);

  /// Decides the fate of datagram number `index` (0, 1, 2, ... in arrival order) arriving at
  /// t_s [s] since the link's epoch (finite, non-decreasing from call to call). Stateful (the
  /// Gilbert-Elliott state, the fifo clamp, the regime schedule cursor), sequential and
  /// deterministic. Real-time safe: noexcept, no allocation, no lock; cost O(1) plus the regime
  /// switches passed since the previous call plus O(log rows) for a trace.
  void decide(std::uint64_t index, double t_s, Decision& out) noexcept;

  /// The delay source's value alone for (index, t_s) [s]: no loss, outage, duplication or fifo
  /// clamp, and no effect on the Gilbert-Elliott chain or the fifo clamp. NaN for a trace drop
  /// row. Real-time safe; any t_s order is allowed (earlier times replay the schedule from 0).
  double delay_s(std::uint64_t index, double t_s) noexcept;

  /// The regime in force at t_s (0 without regimes). Any t_s order is allowed, as for delay_s().
  /// Real-time safe.
  int regime_at(double t_s) noexcept;

  /// Back to the state at construction (chain in good, no fifo clamp, schedule at switch 0).
  /// Real-time safe.
  void reset() noexcept;

  const LinkConfig& config() const noexcept { return config_; }

 private:
  // Position in the regime schedule: regime `regime` holds on [start_s, next_s); `switches`
  // switches happened before start_s.
  struct Schedule {
    std::uint64_t switches = 0;
    int regime = 0;
    double start_s = 0.0;
    double next_s = 0.0;
  };

  void restart_schedule() noexcept;
  int advance_schedule(double t_s) noexcept;
  double dwell_s(std::uint64_t switch_number, int regime) const noexcept;
  const TraceRow& trace_row(double t_s) const noexcept;

  LinkConfig config_;
  std::vector<DelayModel> models_;  // one per regime, or the single delay model; none for a trace
  std::uint64_t loss_seed_ = 0;     // the per-stream seeds derived from config_.seed
  std::uint64_t transition_seed_ = 0;
  std::uint64_t duplicate_seed_ = 0;
  std::uint64_t dwell_seed_ = 0;
  std::uint64_t choice_seed_ = 0;

  bool bad_state_ = false;   // Gilbert-Elliott
  double last_due_s_ = 0.0;  // fifo: the latest due time given out, -inf before the first
  Schedule schedule_;
};

}  // namespace teleop::netem

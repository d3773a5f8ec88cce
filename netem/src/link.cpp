// The link model: validation, trace files and the per-datagram decision.
#include "teleop/netem/link.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>

#include "teleop/core/csv.hpp"

namespace teleop::netem {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Counters of counter_bits(seed, .) that derive one independent stream seed per purpose from the
// link's seed (ASCII tags, so they are easy to recognise and never collide with each other).
constexpr std::uint64_t kLossStream = 0x6C6F7373ULL;          // "loss"
constexpr std::uint64_t kTransitionStream = 0x67655F7472ULL;  // "ge_tr"
constexpr std::uint64_t kDuplicateStream = 0x64757065ULL;     // "dupe"
constexpr std::uint64_t kDwellStream = 0x6477656C6CULL;       // "dwell"
constexpr std::uint64_t kChoiceStream = 0x63686F6963ULL;      // "choic"
constexpr std::uint64_t kRegimeStream = 0x7265670000ULL;      // "reg" + 16 bits of the regime

void require_probability(Problems& problems, const std::string& path, double p) {
  if (!(p >= 0.0 && p <= 1.0)) problems.add(path, p, "must be a probability in [0, 1]");
}

std::string indexed(const char* name, std::size_t i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

// --- trace text ----------------------------------------------------------------------------------

constexpr const char* kExpected = "expected t_send_s,delay_s or t_send_s,drop";

// The shortest text that reads back to exactly v.
std::string shortest(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : format_double(v);
}

// Why a row cannot be in a trace (empty when it can); `previous_t_s` is the previous row's time
// (-inf for the first row).
std::string row_problem(const TraceRow& row, double previous_t_s) {
  if (!std::isfinite(row.t_send_s))
    return "t_send_s = " + shortest(row.t_send_s) + ": must be finite";
  if (row.t_send_s < previous_t_s) {
    return "t_send_s = " + shortest(row.t_send_s) + ": must be >= the previous row's " +
           shortest(previous_t_s) + " (non-decreasing)";
  }
  if (!row.drop && !(row.delay_s >= 0.0 && std::isfinite(row.delay_s))) {
    return "delay_s = " + shortest(row.delay_s) + ": must be >= 0 and finite";
  }
  return {};
}

}  // namespace

// --- names ---------------------------------------------------------------------------------------

const char* to_string(ReorderMode mode) noexcept {
  switch (mode) {
    case ReorderMode::kFifo:
      return "fifo";
    case ReorderMode::kIndependent:
      return "independent";
  }
  return "unknown";
}

std::optional<ReorderMode> reorder_mode_from_string(std::string_view name) noexcept {
  for (ReorderMode m : {ReorderMode::kFifo, ReorderMode::kIndependent}) {
    if (name == to_string(m)) return m;
  }
  return std::nullopt;
}

const char* to_string(LossKind kind) noexcept {
  switch (kind) {
    case LossKind::kNone:
      return "none";
    case LossKind::kBernoulli:
      return "bernoulli";
    case LossKind::kGilbertElliott:
      return "gilbert_elliott";
  }
  return "unknown";
}

std::optional<LossKind> loss_kind_from_string(std::string_view name) noexcept {
  for (LossKind k : {LossKind::kNone, LossKind::kBernoulli, LossKind::kGilbertElliott}) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

const char* to_string(DropReason reason) noexcept {
  switch (reason) {
    case DropReason::kNone:
      return "none";
    case DropReason::kLoss:
      return "loss";
    case DropReason::kOutage:
      return "outage";
    case DropReason::kTrace:
      return "trace";
  }
  return "unknown";
}

// --- config --------------------------------------------------------------------------------------

void LossConfig::validate(Problems& problems) const {
  if (!loss_kind_from_string(to_string(kind))) {
    problems.add("kind", std::to_string(static_cast<int>(kind)),
                 "must be one of none, bernoulli, gilbert_elliott");
  }
  require_probability(problems, "probability", probability);
  require_probability(problems, "p_good_to_bad", p_good_to_bad);
  require_probability(problems, "p_bad_to_good", p_bad_to_good);
  require_probability(problems, "loss_good", loss_good);
  require_probability(problems, "loss_bad", loss_bad);
}

void OutageConfig::validate(Problems& problems) const {
  problems.require_at_least("start_s", start_s, 0.0);
  problems.require_at_least("duration_s", duration_s, 0.0);
}

void LinkConfig::validate(Problems& problems) const {
  if (!trace.empty() && !regimes.empty()) {
    problems.add("trace", "", "cannot be combined with regimes (give one delay source)");
  }
  if (trace.empty() && regimes.empty()) {
    Problems p;
    delay.validate(p);
    problems.merge(p, "delay");
  }
  for (std::size_t i = 0; i < regimes.size(); ++i) {
    const std::string path = indexed("regimes", i);
    Problems p;
    regimes[i].delay.validate(p);
    problems.merge(p, path + ".delay");
    problems.require_positive(path + ".mean_dwell_s", regimes[i].mean_dwell_s);
  }
  const std::string from = trace_source.empty() ? "" : " (" + trace_source + ")";
  double previous_t_s = -kInf;
  for (std::size_t i = 0; i < trace.size(); ++i) {
    const TraceRow& row = trace[i];
    const std::string path = indexed("trace", i);
    if (!std::isfinite(row.t_send_s)) {
      problems.add(path + ".t_send_s", row.t_send_s, "must be finite" + from);
    } else if (row.t_send_s < previous_t_s) {
      problems.add(path + ".t_send_s", row.t_send_s,
                   "must be >= the previous row's " + format_double(previous_t_s) +
                       " (non-decreasing)" + from);
    }
    if (std::isfinite(row.t_send_s)) previous_t_s = row.t_send_s;
    if (!row.drop && !(row.delay_s >= 0.0 && std::isfinite(row.delay_s))) {
      problems.add(path + ".delay_s", row.delay_s, "must be >= 0 and finite" + from);
    }
  }
  {
    Problems p;
    loss.validate(p);
    problems.merge(p, "loss");
  }
  require_probability(problems, "duplicate_probability", duplicate_probability);
  {
    Problems p;
    outage.validate(p);
    problems.merge(p, "outage");
  }
  if (!reorder_mode_from_string(to_string(reorder))) {
    problems.add("reorder", std::to_string(static_cast<int>(reorder)),
                 "must be one of fifo, independent");
  }
}

namespace {

// The standard normal's kWatchdogDelayQuantile quantile (0.999): 0.5 erfc(z / sqrt 2) = 0.001.
constexpr double kWatchdogNormalZ = 3.090232306167813;

// A delay for people: 4 significant digits (0.2, 1.437).
std::string approx(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

WatchdogDelayBound model_bound(const DelayModelConfig& d) {
  using K = DelayModelConfig::Kind;
  WatchdogDelayBound b;
  switch (d.kind) {
    case K::kConstant:
      b = {d.constant_s, "constant " + approx(d.constant_s) + " s"};
      break;
    case K::kUniform:
      b = {d.uniform_hi_s, "uniform upper end " + approx(d.uniform_hi_s) + " s"};
      break;
    case K::kNormal:
      b.s = d.normal_mean_s + kWatchdogNormalZ * d.normal_stddev_s;
      b.how = "99.9 % quantile of the normal delay (mean + 3.09 sd) " + approx(b.s) + " s";
      break;
    case K::kPareto:
      b.s = d.offset_s + d.pareto_scale_s * std::pow(1.0 - kWatchdogDelayQuantile,
                                                      -1.0 / d.pareto_shape);
      b.how = "99.9 % quantile of the Pareto delay " + approx(b.s) + " s";
      break;
    case K::kPaperJitter: {
      const double top = d.base_s + d.amplitude_s + d.noise_mean_s;
      if (d.noise_variance_s2 == 0.0) {
        b = {top, "the jitter's largest value (base + amplitude + noise mean) " + approx(top) +
                      " s"};
      } else {
        b.s = top + kWatchdogNormalZ * std::sqrt(d.noise_variance_s2);
        b.how = "99.9 % quantile of the jitter at its peak (base + amplitude + noise mean + "
                "3.09 noise sd) " + approx(b.s) + " s";
      }
      break;
    }
  }
  if (b.s > d.max_s) {
    b.s = d.max_s;
    b.how += ", clamped to max_s " + approx(d.max_s) + " s";
  } else if (b.s < d.min_s) {
    b.s = d.min_s;
    b.how += ", raised to min_s " + approx(d.min_s) + " s";
  }
  return b;
}

}  // namespace

WatchdogDelayBound watchdog_delay_bound(const LinkConfig& l) {
  if (!l.trace.empty()) {
    const double m = max_delay_s(l);
    return {m, "the trace's largest delay " + approx(m) + " s"};
  }
  if (!l.regimes.empty()) {
    WatchdogDelayBound worst;
    std::size_t k = 0;
    for (std::size_t i = 0; i < l.regimes.size(); ++i) {
      WatchdogDelayBound b = model_bound(l.regimes[i].delay);
      if (i == 0 || b.s > worst.s) {
        worst = std::move(b);
        k = i;
      }
    }
    worst.how = "regime " + std::to_string(k) + "'s " + worst.how;
    return worst;
  }
  return model_bound(l.delay);
}

std::uint64_t regime_seed(std::uint64_t link_seed, std::size_t k) noexcept {
  return counter_bits(link_seed, kRegimeStream + static_cast<std::uint64_t>(k));
}

void reseed(LinkConfig& link, std::uint64_t seed, std::uint64_t delay_seed) {
  link.seed = seed;
  link.delay.seed = delay_seed;
  for (std::size_t k = 0; k < link.regimes.size(); ++k) {
    link.regimes[k].delay.seed = regime_seed(seed, k);
  }
}

// --- trace files ---------------------------------------------------------------------------------

std::vector<TraceRow> load_trace(const std::string& path) {
  std::ifstream in(path);
  // libstdc++'s filebuf opens with fopen, which sets errno.
  if (!in) throw ConfigError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<TraceRow> rows;
  bool header_allowed = true;
  double previous_t_s = -kInf;
  csv::for_each_line(
      in,
      [&](const csv::Line& line) {
        const bool two_fields = line.cells.size() == 2;
        const std::string& second = two_fields ? line.cells[1] : line.cells[0];
        if (header_allowed && two_fields && line.cells[0] == "t_send_s" && second == "delay_s") {
          header_allowed = false;
          return;
        }
        header_allowed = false;
        const std::string where = csv::where(path, line.number);
        const std::optional<double> t = two_fields ? csv::to_number(line.cells[0]) : std::nullopt;
        const std::optional<double> d =
            two_fields && second != "drop" ? csv::to_number(second) : std::nullopt;
        if (!t || (second != "drop" && !d)) {
          throw ConfigError(where + kExpected + ", got '" + std::string(line.text) + "'");
        }
        const TraceRow row{*t, d ? *d : 0.0, !d, line.number};
        const std::string problem = row_problem(row, previous_t_s);
        if (!problem.empty()) throw ConfigError(where + problem);
        previous_t_s = row.t_send_s;
        rows.push_back(row);
      },
      '#');
  if (in.bad()) throw ConfigError(path + ": read error");
  if (rows.empty()) throw ConfigError(path + ": no rows (" + kExpected + ")");
  return rows;
}

void save_trace(const std::string& path, const std::vector<TraceRow>& rows) {
  double previous_t_s = -kInf;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string problem = row_problem(rows[i], previous_t_s);
    if (!problem.empty()) {
      throw std::invalid_argument(path + ": row " + std::to_string(i) + ": " + problem);
    }
    previous_t_s = rows[i].t_send_s;
  }
  std::ofstream out(path, std::ios::out | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << "t_send_s,delay_s\n";
  for (const TraceRow& row : rows) {
    out << shortest(row.t_send_s) << ',' << (row.drop ? std::string("drop") : shortest(row.delay_s))
        << '\n';
  }
  out.flush();
  if (!out) throw std::runtime_error(path + ": write error");
}

// --- link ----------------------------------------------------------------------------------------

Link::Link(const LinkConfig& config) : config_(config) {
  Problems problems;
  config_.validate(problems);
  problems.throw_if_any("link");
  if (config_.trace.empty()) {
    if (config_.regimes.empty()) {
      models_.emplace_back(config_.delay);
    } else {
      models_.reserve(config_.regimes.size());
      for (const RegimeConfig& r : config_.regimes) models_.emplace_back(r.delay);
    }
  }
  loss_seed_ = counter_bits(config_.seed, kLossStream);
  transition_seed_ = counter_bits(config_.seed, kTransitionStream);
  duplicate_seed_ = counter_bits(config_.seed, kDuplicateStream);
  dwell_seed_ = counter_bits(config_.seed, kDwellStream);
  choice_seed_ = counter_bits(config_.seed, kChoiceStream);
  reset();
}

void Link::reset() noexcept {
  bad_state_ = false;
  last_due_s_ = -kInf;
  restart_schedule();
}

double Link::dwell_s(std::uint64_t switch_number, int regime) const noexcept {
  // Exponential by inversion; the uniform is in the open (0, 1), so the log is finite.
  const double u = counter_uniform(dwell_seed_, switch_number);
  return -config_.regimes[static_cast<std::size_t>(regime)].mean_dwell_s * std::log(u);
}

void Link::restart_schedule() noexcept {
  schedule_ = Schedule{};
  // Fewer than two regimes never switch.
  schedule_.next_s = config_.regimes.size() > 1 ? dwell_s(0, 0) : kInf;
}

int Link::advance_schedule(double t_s) noexcept {
  // The cursor only speeds up non-decreasing queries; an earlier time replays from switch 0, so
  // the answer is always the same function of t_s.
  if (t_s < schedule_.start_s && schedule_.switches > 0) restart_schedule();
  if (!std::isfinite(t_s)) return schedule_.regime;  // +inf would never stop switching
  const int n = static_cast<int>(config_.regimes.size());
  while (t_s >= schedule_.next_s) {
    // Uniform among the n - 1 others: step forward by 1 .. n-1 (the min() guards the rounding of
    // u (n - 1) up to n - 1 for u just below 1).
    const double u = counter_uniform(choice_seed_, schedule_.switches);
    const int step = std::min(1 + static_cast<int>(u * static_cast<double>(n - 1)), n - 1);
    ++schedule_.switches;
    schedule_.regime = (schedule_.regime + step) % n;
    schedule_.start_s = schedule_.next_s;
    schedule_.next_s = schedule_.start_s + dwell_s(schedule_.switches, schedule_.regime);
  }
  return schedule_.regime;
}

int Link::regime_at(double t_s) noexcept { return advance_schedule(t_s); }

const TraceRow& Link::trace_row(double t_s) const noexcept {
  const std::vector<TraceRow>& rows = config_.trace;
  const auto after = std::upper_bound(rows.begin(), rows.end(), t_s,
                                      [](double t, const TraceRow& r) { return t < r.t_send_s; });
  return after == rows.begin() ? rows.front() : *(after - 1);
}

double Link::delay_s(std::uint64_t index, double t_s) noexcept {
  if (!config_.trace.empty()) {
    const TraceRow& row = trace_row(t_s);
    return row.drop ? std::numeric_limits<double>::quiet_NaN() : row.delay_s;
  }
  return models_[static_cast<std::size_t>(advance_schedule(t_s))].delay_s(index, t_s);
}

void Link::decide(std::uint64_t index, double t_s, Decision& out) noexcept {
  // Loss first: the Gilbert-Elliott chain moves for every datagram, whatever happens to it.
  bool lost = false;
  const LossConfig& loss = config_.loss;
  switch (loss.kind) {
    case LossKind::kNone:
      break;
    case LossKind::kBernoulli:
      lost = counter_uniform(loss_seed_, index) < loss.probability;
      break;
    case LossKind::kGilbertElliott: {
      lost = counter_uniform(loss_seed_, index) < (bad_state_ ? loss.loss_bad : loss.loss_good);
      const double u = counter_uniform(transition_seed_, index);
      bad_state_ = bad_state_ ? !(u < loss.p_bad_to_good) : u < loss.p_good_to_bad;
      break;
    }
  }

  double delay = 0.0;
  bool trace_drop = false;
  if (!config_.trace.empty()) {
    const TraceRow& row = trace_row(t_s);
    trace_drop = row.drop;
    delay = row.delay_s;
  } else {
    delay = models_[static_cast<std::size_t>(advance_schedule(t_s))].delay_s(index, t_s);
  }

  DropReason reason = DropReason::kNone;
  if (config_.outage.contains(t_s)) {
    reason = DropReason::kOutage;
  } else if (trace_drop) {
    reason = DropReason::kTrace;
  } else if (lost) {
    reason = DropReason::kLoss;
  }
  if (reason != DropReason::kNone) {
    out.drop = reason;
    out.due_s = t_s;
    out.delay_s = 0.0;
    out.duplicate = false;
    return;
  }

  double due_s = t_s + delay;
  if (config_.reorder == ReorderMode::kFifo) {
    if (due_s < last_due_s_) due_s = last_due_s_;
    if (std::isfinite(due_s)) last_due_s_ = due_s;  // a NaN t_s must not poison the clamp
  }
  out.drop = DropReason::kNone;
  out.due_s = due_s;
  out.delay_s = due_s - t_s;
  // counter_uniform() is never 0 or 1, so probabilities 0 and 1 are exact.
  out.duplicate = counter_uniform(duplicate_seed_, index) < config_.duplicate_probability;
}

}  // namespace teleop::netem

// metrics.json figures from step records.
#include "teleop/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "teleop/core/json_writer.hpp"

namespace teleop::metrics {
namespace {

// Largest |x|; NaN if any entry is NaN (std::max would drop it).
double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) {
    if (std::isnan(x)) return x;
    m = std::max(m, std::abs(x));
  }
  return m;
}

bool finite_below(const std::vector<double>& v, double limit) {
  for (double x : v) {
    if (!std::isfinite(x) || std::abs(x) > limit) return false;
  }
  return true;
}

double max_step(const std::vector<double>& now, const std::vector<double>& prev) {
  double m = 0.0;
  for (size_t k = 0; k < now.size() && k < prev.size(); ++k)
    m = std::max(m, std::abs(now[k] - prev[k]));
  return m;
}

double tv(const std::vector<double>& now, const std::vector<double>& prev) {
  double s = 0.0;
  for (size_t k = 0; k < now.size() && k < prev.size(); ++k) s += std::abs(now[k] - prev[k]);
  return s;
}

// In ms; null (NaN) when nothing was measured. Unknown values (NaN) are left out.
Percentiles percentiles_ms(const std::vector<double>& v) {
  const Percentiles p = percentiles(v);
  return {1e3 * p.p50, 1e3 * p.p99, 1e3 * p.max};
}

using json::number;

// null as a whole when nothing was measured (a side's metrics.json for the direction it does
// not receive, a run without ground truth): no figure rather than a zero.
std::string pct(const Percentiles& p) {
  if (std::isnan(p.p50) && std::isnan(p.p99) && std::isnan(p.max)) return "null";
  return "{\"p50\": " + number(p.p50) + ", \"p99\": " + number(p.p99) + ", \"max\": " + number(p.max) + "}";
}

}  // namespace

MetricsAccumulator::MetricsAccumulator(std::string controller, const MetricsSettings& settings)
    : controller_(std::move(controller)), s_(settings) {}

void MetricsAccumulator::add(const recording::StepRecord& st) {
  if (steps_ == 0) first_t_ = st.t;
  // A side absent from a merged step (not started yet, restarted, ended early) is left out.
  const double em = st.has_master ? max_abs(st.em) : 0.0;
  const double es = st.has_slave ? max_abs(st.es) : 0.0;
  const double E = std::isnan(em) ? em : std::max(em, es);
  if (st.t >= s_.late_from_s) {
    sum_sq_late_ += E * E;
    max_late_ = std::max(max_late_, E);
    ++late_steps_;
  }
  if (!(E <= s_.settle_tol_rad)) {  // NaN counts as a violation
    violated_ = true;
    settle_t_ = st.t + s_.step_s;  // earliest candidate: the next step
  }
  if (st.has_master) peak_ = std::max(peak_, max_abs(st.fm));
  if (st.has_slave) peak_ = std::max(peak_, max_abs(st.fs));
  if (steps_ > 0) {
    const bool m = st.has_master && prev_has_m_, s = st.has_slave && prev_has_s_;
    tv_ += (m ? tv(st.fm, prev_fm_) : 0.0) + (s ? tv(st.fs, prev_fs_) : 0.0);
    max_step_ = std::max({max_step_, m ? max_step(st.fm, prev_fm_) : 0.0,
                          s ? max_step(st.fs, prev_fs_) : 0.0});
  }
  prev_has_m_ = st.has_master;
  prev_has_s_ = st.has_slave;
  constexpr int kHold = 1;  // control::SafetyMode::kHold
  if (st.has_master) {
    hold_m_ += st.mode_m == kHold;
    entries_m_ += st.mode_m == kHold && prev_mode_m_ != kHold;
    prev_mode_m_ = st.mode_m;
  }
  if (st.has_slave) {
    hold_s_ += st.mode_s == kHold;
    entries_s_ += st.mode_s == kHold && prev_mode_s_ != kHold;
    prev_mode_s_ = st.mode_s;
  }
  const int lim = st.limits_m | st.limits_s;
  lim_torque_ += (lim & 1) != 0;
  lim_velocity_ += (lim & 2) != 0;
  lim_position_ += (lim & 4) != 0;
  prev_fm_ = st.fm;
  prev_fs_ = st.fs;
  const double L = s_.bound_limit;
  if (st.has_master) {
    for (const std::vector<double>* v : {&st.qm, &st.dqm, &st.em, &st.fm})
      if (!finite_below(*v, L)) bounded_ = false;
  }
  if (st.has_slave) {
    for (const std::vector<double>* v : {&st.qs, &st.dqs, &st.es, &st.fs})
      if (!finite_below(*v, L)) bounded_ = false;
  }
  dtm_.push_back(st.dtm_transport);
  dts_.push_back(st.dts_transport);
  age_m_.push_back(st.dtm);
  age_s_.push_back(st.dts);
  ++steps_;
}

void MetricsAccumulator::commit(std::size_t steps) {
  for (std::vector<double>* v : {&dtm_, &dts_, &age_m_, &age_s_}) {
    v->resize(v->size() + steps);
    v->resize(v->size() - steps);
  }
}

Metrics MetricsAccumulator::finish() const {
  Metrics m;
  m.controller = controller_;
  m.steps = steps_;
  m.duration_s = static_cast<double>(steps_) * s_.step_s;
  m.settle_tol_rad = s_.settle_tol_rad;
  m.late_from_s = s_.late_from_s;
  const double end_t = first_t_ + m.duration_s;
  if (!violated_)
    m.settle_time_s = first_t_;
  else if (settle_t_ < end_t - 0.5 * s_.step_s)
    m.settle_time_s = settle_t_;
  // An empty late window (the run ended before late_from_s) has no figure: NaN, null in JSON.
  m.rms_error_late_rad =
      late_steps_ ? std::sqrt(sum_sq_late_ / static_cast<double>(late_steps_)) : NAN;
  m.max_error_late_rad = late_steps_ ? max_late_ : NAN;
  m.late_steps = late_steps_;
  m.peak_torque_nm = peak_;
  m.torque_tv_rate_nm_per_s = m.duration_s > 0 ? tv_ / m.duration_s : 0.0;
  m.bounded = bounded_ && (late_steps_ == 0 || std::isfinite(m.rms_error_late_rad)) &&
              std::isfinite(peak_);
  m.delay_fwd_ms = percentiles_ms(dtm_);
  m.delay_bwd_ms = percentiles_ms(dts_);
  m.age_fwd_ms = percentiles_ms(age_m_);
  m.age_bwd_ms = percentiles_ms(age_s_);
  m.safe_hold_s_master = static_cast<double>(hold_m_) * s_.step_s;
  m.safe_hold_s_slave = static_cast<double>(hold_s_) * s_.step_s;
  m.safe_hold_entries_master = entries_m_;
  m.safe_hold_entries_slave = entries_s_;
  m.torque_limit_steps = lim_torque_;
  m.velocity_limit_steps = lim_velocity_;
  m.position_limit_steps = lim_position_;
  m.max_torque_step_nm = max_step_;
  return m;
}

bool late_window_empty(const Metrics& m) { return m.late_steps == 0; }

std::string figure_text(double v, const char* format) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

std::vector<std::string> empty_figure_warnings(const Metrics& m) {
  std::vector<std::string> w;
  if (late_window_empty(m)) {
    w.push_back("no step at t >= " + figure_text(m.late_from_s, "%g") + " s (late_from_s) in this " +
                figure_text(m.duration_s, "%g") +
                " s run: rms_error_late_rad and max_error_late_rad are n/a (null in "
                "metrics.json); run longer or lower metrics.late_from_s");
  }
  return w;
}

std::vector<std::pair<std::string, std::string>> to_pairs(const Metrics& m) {
  std::vector<std::pair<std::string, std::string>> pairs = {
      {"controller", "\"" + m.controller + "\""},
      {"duration_s", number(m.duration_s)},
      {"settle_time_s", m.settle_time_s ? number(*m.settle_time_s) : "null"},
      {"settle_tol_rad", number(m.settle_tol_rad)},
      {"rms_error_late_rad", number(m.rms_error_late_rad)},
      {"max_error_late_rad", number(m.max_error_late_rad)},
      {"late_from_s", number(m.late_from_s)},
      {"peak_torque_nm", number(m.peak_torque_nm)},
      {"torque_tv_rate_nm_per_s", number(m.torque_tv_rate_nm_per_s)},
      {"bounded", m.bounded ? "true" : "false"},
      {"steps", std::to_string(m.steps)},
      {"delay_fwd_ms", pct(m.delay_fwd_ms)},
      {"delay_bwd_ms", pct(m.delay_bwd_ms)},
      {"age_fwd_ms", pct(m.age_fwd_ms)},
      {"age_bwd_ms", pct(m.age_bwd_ms)},
      {"safe_hold_s",
       "{\"master\": " + number(m.safe_hold_s_master) + ", \"slave\": " + number(m.safe_hold_s_slave) + "}"},
      {"safe_hold_entries", "{\"master\": " + std::to_string(m.safe_hold_entries_master) +
                                ", \"slave\": " + std::to_string(m.safe_hold_entries_slave) + "}"},
      {"limit_steps", "{\"torque\": " + std::to_string(m.torque_limit_steps) +
                          ", \"velocity\": " + std::to_string(m.velocity_limit_steps) +
                          ", \"position\": " + std::to_string(m.position_limit_steps) + "}"},
      {"max_torque_step_nm", number(m.max_torque_step_nm)},
  };
  if (m.network) {
    const NetworkMetrics& n = *m.network;
    pairs.push_back({"delay_est_error_ms", "{\"p50\": " + number(n.delay_est_error_p50_ms) +
                                               ", \"p99\": " + number(n.delay_est_error_p99_ms) +
                                               "}"});
    pairs.push_back({"loss_fwd", number(n.loss_fwd)});
    pairs.push_back({"loss_bwd", number(n.loss_bwd)});
    pairs.push_back({"deadline_miss_ratio", number(n.deadline_miss_ratio)});
    pairs.push_back({"samples_rejected", std::to_string(n.samples_rejected)});
  }
  return pairs;
}

std::string to_json(const Metrics& m) {
  std::string out = "{\n";
  const auto pairs = to_pairs(m);
  for (size_t k = 0; k < pairs.size(); ++k) {
    out +=
        "  \"" + pairs[k].first + "\": " + pairs[k].second + (k + 1 < pairs.size() ? ",\n" : "\n");
  }
  out += "}\n";
  return out;
}

}  // namespace teleop::metrics

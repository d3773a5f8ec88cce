// Joining a networked run's two recordings (see merge.hpp).
#include "teleop/metrics/merge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "teleop/core/quantile.hpp"

namespace teleop::metrics {
namespace {

using recording::StepRecord;

void nan_fill(std::vector<double>& v) { std::fill(v.begin(), v.end(), NAN); }

}  // namespace

Merged merge_sides(const recording::Contents& master, const recording::Contents& slave) {
  Merged out;
  out.run.header = master.header;
  out.run.complete = master.complete && slave.complete;
  out.run.truncated = master.truncated || slave.truncated;
  const double h = master.header.step_s > 0 ? master.header.step_s : 1e-3;
  const int dof = master.header.dof > 0 ? master.header.dof : slave.header.dof;
  auto k_of = [h](const StepRecord& r) { return std::llround(r.t / h); };
  if (master.steps.empty() && slave.steps.empty()) return out;
  long long k0 = INT64_MAX, k1 = INT64_MIN;
  for (const recording::Contents* c : {&master, &slave}) {
    if (c->steps.empty()) continue;
    k0 = std::min(k0, k_of(c->steps.front()));
    k1 = std::max(k1, k_of(c->steps.back()));
  }
  StepRecord blank;
  blank.resize(dof);
  for (std::vector<double>* v : {&blank.qm, &blank.qs, &blank.dqm, &blank.dqs, &blank.em, &blank.es,
                                 &blank.dem, &blank.des, &blank.sm, &blank.ss, &blank.fm, &blank.fs,
                                 &blank.fh, &blank.fe})
    nan_fill(*v);
  blank.dtm = blank.dts = blank.dtm_transport = blank.dts_transport = NAN;
  blank.wm_norm = blank.ws_norm = NAN;
  blank.dt_est_s = blank.dt_true_s = blank.dtm_est = blank.dts_est = NAN;
  blank.has_master = blank.has_slave = false;
  out.run.steps.assign(static_cast<std::size_t>(k1 - k0 + 1), blank);
  for (std::size_t k = 0; k < out.run.steps.size(); ++k)
    out.run.steps[k].t = static_cast<double>(k0 + static_cast<long long>(k)) * h;

  std::vector<double> err;
  std::size_t late = 0, side_steps = 0;
  for (const bool is_master : {true, false}) {
    const recording::Contents& c = is_master ? master : slave;
    std::int64_t last = -1;
    for (const StepRecord& s : c.steps) {
      const long long k = k_of(s);
      if (k < k0 || k > k1) continue;
      StepRecord& r = out.run.steps[static_cast<std::size_t>(k - k0)];
      recording::copy_side(recording::side_fields(is_master), s, r);
      // Each side's estimate of its incoming direction: the slave's is the forward one.
      (is_master ? r.dts_est : r.dtm_est) = s.dt_est_s;
      SideSpan& span = is_master ? out.master : out.slave;
      if (span.empty) span.first_t = r.t;
      span.empty = false;
      span.last_t = r.t;
      if (is_master) {  // the networked-only fields of the merged record: the master's
        r.dt_est_s = s.dt_est_s;
        r.dt_true_s = s.dt_true_s;
        r.offset_est_s = s.offset_est_s;
        r.lateness_s = s.lateness_s;
        r.remote_seq = s.remote_seq;
      }
      late += s.lateness_s > h;
      ++side_steps;
      // Each newly received sample once: the estimate's error against the truth.
      if (s.remote_seq != last && s.remote_seq >= 0 && std::isfinite(s.dt_true_s))
        err.push_back(std::abs(s.dt_est_s - s.dt_true_s) * 1e3);
      last = s.remote_seq;
    }
  }
  out.network.delay_est_error_p50_ms = quantile(err, 0.5);
  out.network.delay_est_error_p99_ms = quantile(err, 0.99);
  out.network.deadline_miss_ratio =
      side_steps ? static_cast<double>(late) / static_cast<double>(side_steps) : NAN;
  for (const bool is_master : {true, false}) {
    std::size_t absent = 0;
    for (const StepRecord& r : out.run.steps) absent += !(is_master ? r.has_master : r.has_slave);
    if (absent == 0) continue;
    char b[200];
    std::snprintf(b, sizeof b,
                  "the %s has no record for %zu of the %zu steps (%.1f s): its figures there are "
                  "empty",
                  is_master ? "master" : "slave", absent, out.run.steps.size(),
                  static_cast<double>(absent) * h);
    out.notes.push_back(b);
  }
  return out;
}

std::string ended_early(const Merged& m) {
  const double h = m.run.header.step_s > 0 ? m.run.header.step_s : 1e-3;
  if (m.master.empty || m.slave.empty) return "";
  const bool master_first = m.master.last_t < m.slave.last_t;
  const SideSpan& gone = master_first ? m.master : m.slave;
  const SideSpan& other = master_first ? m.slave : m.master;
  if (other.last_t - gone.last_t <= 1.5 * h) return "";
  char b[160];
  std::snprintf(b, sizeof b, "the %s ended early, at t = %.2f s, %.2f s before the %s's end",
                master_first ? "master" : "slave", gone.last_t + h, other.last_t - gone.last_t,
                master_first ? "slave" : "master");
  return b;
}

}  // namespace teleop::metrics

// trajectory.csv: one row every log period with the columns the issue fixes
// (t, qm_*, qs_*, dqm_*, dqs_*, em_*, es_*, Sm_*, Ss_*, Fm_*, Fs_*, Fh_*, Fe_*, dTm, dTs: the age
// at use of the sample in use, t - t_send), then the velocity errors dem_*, des_*, the safety
// modes mode_m, mode_s (nan where a merged run has no record of that side), the transport delays
// of the samples in use dTm_transport, dTs_transport (t_recv - t_send), and the receivers'
// estimates of them dTm_est, dTs_est (a merged networked run; nan elsewhere).
#pragma once

#include <cstdio>
#include <string>

#include "teleop/recording/recording.hpp"

namespace teleop::metrics {

class TrajectoryCsv {
 public:
  /// Opens `path` and writes the header; throws std::runtime_error if it cannot.
  /// Every `decimation`-th step added becomes a row (the first one included).
  TrajectoryCsv(const std::string& path, int dof, long decimation);
  ~TrajectoryCsv();
  TrajectoryCsv(const TrajectoryCsv&) = delete;
  TrajectoryCsv& operator=(const TrajectoryCsv&) = delete;

  void add(const recording::StepRecord& step);
  void close();

 private:
  std::FILE* f_ = nullptr;
  int dof_;
  long decimation_, count_ = 0;
};

/// Steps per row for a log period and a control step (at least 1).
long decimation_for(double log_period_s, double step_s);

}  // namespace teleop::metrics

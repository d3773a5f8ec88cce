// trajectory.csv writer.
#include "teleop/metrics/trajectory_csv.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace teleop::metrics {

long decimation_for(double log_period_s, double step_s) {
  const long d = std::lround(log_period_s / step_s);
  return d < 1 ? 1 : d;
}

TrajectoryCsv::TrajectoryCsv(const std::string& path, int dof, long decimation)
    : dof_(dof), decimation_(decimation) {
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw std::runtime_error(path + ": cannot create");
  std::string h = "t";
  for (const char* name :
       {"qm", "qs", "dqm", "dqs", "em", "es", "Sm", "Ss", "Fm", "Fs", "Fh", "Fe"}) {
    for (int j = 1; j <= dof; ++j) h += std::string(",") + name + "_" + std::to_string(j);
  }
  h += ",dTm,dTs";
  // Beyond the fixed columns: the velocity errors the controllers used.
  for (const char* name : {"dem", "des"}) {
    for (int j = 1; j <= dof; ++j) h += std::string(",") + name + "_" + std::to_string(j);
  }
  // And the safety layer's mode per side (0 control, 1 safe hold, 2 resuming).
  h += ",mode_m,mode_s";
  // The transport delay of the sample in use (dTm, dTs above are its age at use, t - t_send).
  h += ",dTm_transport,dTs_transport";
  // The receivers' estimates of the transport delays (a merged networked run; nan elsewhere).
  h += ",dTm_est,dTs_est\n";
  std::fputs(h.c_str(), f_);
}

TrajectoryCsv::~TrajectoryCsv() { close(); }

void TrajectoryCsv::add(const recording::StepRecord& s) {
  if (count_++ % decimation_ != 0 || !f_) return;
  // std::to_chars: the shortest exact digits, several times faster than printf.
  char buf[1024];
  char* p = buf;
  char* const end = buf + sizeof buf;
  p = std::to_chars(p, end, s.t, std::chars_format::fixed, 6).ptr;
  auto put = [&](double v) {
    *p++ = ',';
    p = std::to_chars(p, end, v, std::chars_format::general, 9).ptr;
  };
  for (const std::vector<double>* v :
       {&s.qm, &s.qs, &s.dqm, &s.dqs, &s.em, &s.es, &s.sm, &s.ss, &s.fm, &s.fs, &s.fh, &s.fe}) {
    for (int j = 0; j < dof_; ++j) put((*v)[static_cast<size_t>(j)]);
  }
  put(s.dtm);
  put(s.dts);
  for (const std::vector<double>* v : {&s.dem, &s.des}) {
    for (int j = 0; j < dof_; ++j) put((*v)[static_cast<size_t>(j)]);
  }
  put(s.has_master ? static_cast<double>(s.mode_m)
                   : NAN);  // a side with no record of this step has no mode
  put(s.has_slave ? static_cast<double>(s.mode_s) : NAN);
  put(s.dtm_transport);
  put(s.dts_transport);
  put(s.dtm_est);
  put(s.dts_est);
  *p++ = '\n';
  std::fwrite(buf, 1, static_cast<size_t>(p - buf), f_);
}

void TrajectoryCsv::close() {
  if (f_) std::fclose(f_);
  f_ = nullptr;
}

}  // namespace teleop::metrics

// The step outputs of one run (see run_outputs.hpp).
#include "teleop/metrics/run_outputs.hpp"

#include <charconv>
#include <filesystem>
#include <stdexcept>

namespace teleop::metrics {

RunOutputs::RunOutputs(const std::string& dir, const recording::HeaderInfo& h, Files files)
    : dir_((std::filesystem::create_directories(dir), dir)),
      metrics_(h.controller, {h.late_from_s, h.settle_tol_rad, h.bound_limit, h.step_s}, h.dof) {
  if (files.recording) writer_ = std::make_unique<recording::Writer>(recording_path(), h);
  if (files.trajectory)
    csv_ = std::make_unique<TrajectoryCsv>(trajectory_path(), h.dof,
                                           decimation_for(h.log_period_s, h.step_s));
  if (files.wave_energy && h.controller == "wave") {
    wave_csv_.reset(std::fopen(wave_energy_path().c_str(), "w"));
    if (!wave_csv_) throw std::runtime_error(wave_energy_path() + ": cannot create");
    std::fputs("t,E_wave\n", wave_csv_.get());
  }
}

void RunOutputs::add(const recording::StepRecord& step) {
  on_recording([&](recording::Writer& w) { w.write(step); });
  if (csv_) csv_->add(step);
  metrics_.add(step);
  if (wave_csv_) {  // as trajectory.csv writes its numbers
    char buf[64];
    char* p = std::to_chars(buf, buf + sizeof buf, step.t, std::chars_format::fixed, 6).ptr;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf - 1, metrics_.wave_energy(), std::chars_format::general,
                      9)
            .ptr;
    *p++ = '\n';
    std::fwrite(buf, 1, static_cast<std::size_t>(p - buf), wave_csv_.get());
  }
}

void RunOutputs::flush() {
  on_recording([](recording::Writer& w) { w.flush(); });
}

Metrics RunOutputs::finish(const std::optional<NetworkMetrics>& network) {
  on_recording([](recording::Writer& w) { w.close(); });
  if (csv_) csv_->close();
  if (wave_csv_ && std::fclose(wave_csv_.release()) != 0)
    throw std::runtime_error(wave_energy_path() + ": write failed");
  Metrics m = metrics_.finish();
  m.network = network;
  write_json(metrics_path(), m);
  return m;
}

}  // namespace teleop::metrics

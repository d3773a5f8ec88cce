// The step outputs of one run in one directory, assembled once for every producer (teleop-sim,
// a networked side, teleop-report): recording.mcap, trajectory.csv and wave_energy.csv (each
// optional) and the metrics, fed one step at a time; finish() writes metrics.json
// (docs/metrics.md).
#pragma once

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/trajectory_csv.hpp"
#include "teleop/recording/recording.hpp"

namespace teleop::metrics {

class RunOutputs {
 public:
  struct Files {
    bool recording = true;   ///< recording.mcap
    bool trajectory = true;  ///< trajectory.csv
    /// wave_energy.csv, for a run of the wave-variable law only: `t` and `E_wave`, the wave
    /// channel's stored energy [J] (MetricsAccumulator::wave_energy), at every step (the
    /// energy is a sum over every step; trajectory.csv keeps one in log_period_s).
    bool wave_energy = false;
  };

  /// Creates `dir` and the files; the header gives the metric settings, the step and the dof.
  /// Throws std::runtime_error naming a file that cannot be created.
  RunOutputs(const std::string& dir, const recording::HeaderInfo& header, Files files);

  void add(const recording::StepRecord& step);
  /// Pushes the recording's buffered steps to the file.
  void flush();
  /// Commits the metrics' memory for `steps` steps up front (resident memory stays flat).
  void commit(std::size_t steps) { metrics_.commit(steps); }
  /// Closes the files, writes metrics.json (with the networked run's figures when given) and
  /// returns the figures.
  Metrics finish(const std::optional<NetworkMetrics>& network = std::nullopt);
  /// Why the recording stopped being written, empty while it is written. A recording that cannot
  /// be written (a full disk, an I/O error) is given up at the first error, its file closed where
  /// it stood (it reads back up to its last complete chunk), and the run goes on: its metrics, its
  /// CSV and, on a side, the control loop. The caller says so (side.json, teleop-sim's exit).
  const std::string& recording_error() const { return recording_error_; }

  std::string recording_path() const { return path(recording::kFileName); }
  std::string trajectory_path() const { return path("trajectory.csv"); }
  std::string metrics_path() const { return path("metrics.json"); }
  std::string wave_energy_path() const { return path("wave_energy.csv"); }

 private:
  std::string path(const char* name) const { return (std::filesystem::path(dir_) / name).string(); }
  // Runs `f` on the recording's writer, if there is one still; its first error gives it up.
  template <class F>
  void on_recording(F&& f) {
    if (!writer_) return;
    try {
      f(*writer_);
    } catch (const std::exception& e) {
      recording_error_ = e.what();
      writer_.reset();
    }
  }

  std::string dir_;
  std::unique_ptr<recording::Writer> writer_;
  std::string recording_error_;
  std::unique_ptr<TrajectoryCsv> csv_;
  struct CloseFile {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };
  std::unique_ptr<std::FILE, CloseFile> wave_csv_;
  MetricsAccumulator metrics_;
};

}  // namespace teleop::metrics

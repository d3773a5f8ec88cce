// Recording files (docs/design.md#outputs): a header, one record per control step, a footer.
// The steps are StepRecords (step_record.hpp), written and read through the field table.
#pragma once

#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "teleop/recording/step_record.hpp"

namespace teleop::recording {

/// One time window of the scenario (an operator's push, a contact, an outage) [s].
struct ScenarioWindow {
  double t_start_s = 0.0, t_end_s = 0.0;
  /// "operator", "contact (passive)", "contact (non-passive)", "outage, forward", ...
  std::string kind;
};

/// What the header says about the run (mirrors recording.proto Header).
struct HeaderInfo {
  std::string software_version;
  std::string producer;
  std::string scenario_path;
  std::string scenario_text;
  std::string controller;
  int dof = 0;
  double step_s = 0.0;
  std::uint64_t seed = 0;
  std::int64_t start_unix_ns = 0;
  double late_from_s = 10.0, settle_tol_rad = 0.02, bound_limit = 1e6;
  double log_period_s = 0.01;
  /// The sides the steps hold: both (teleop-sim, a merged run) or the producer's.
  bool has_master = true, has_slave = true;
  int format_version = 2;  ///< as read: 1 for a recording made before the field table
  /// The scenario as resolved when the run started (its name and windows), so that a report
  /// never parses scenario_text again. False as read from a recording made before it.
  bool has_scenario_summary = false;
  std::string scenario_name;
  std::vector<ScenarioWindow> scenario_windows;
};

/// Writes a recording. Not for the real-time thread (it serializes and does file I/O).
class Writer {
 public:
  /// Creates the file and writes the header (with the step schema of the header's sides);
  /// throws std::runtime_error if it cannot.
  Writer(const std::string& path, const HeaderInfo& header);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void write(const StepRecord& step);
  /// Pushes buffered records to the file (the OS may still cache them).
  void flush();
  /// Writes the footer and closes; the destructor does it too.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Everything a recording holds, as read back.
struct Contents {
  HeaderInfo header;
  std::vector<StepRecord> steps;
  bool complete = false;   ///< the footer was found
  bool truncated = false;  ///< the file ended inside a record (the tail was lost)
};

/// Reads a whole recording; throws std::runtime_error if the file is missing or has no header.
/// A truncated tail is reported in Contents, not thrown. Format 1 recordings (old field names)
/// read into the same StepRecords; a side a file does not hold is marked absent (NaN values).
Contents read(const std::string& path);

}  // namespace teleop::recording

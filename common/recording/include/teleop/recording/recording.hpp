// Recording files (docs/design.md#outputs, docs/metrics.md#the-recording): `recording.mcap`, an
// MCAP file (https://mcap.dev/spec, version 0) whose channels are common/channels' (the session
// header, each side's step record, state, frames, safety events and external input, the link's
// samples per direction); read() also reads the older length-delimited `recording.pb` (formats
// 1 and 2). The steps are StepRecords (step_record.hpp), written and read through the field table.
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
  /// As read: 3 for recording.mcap, 2 for a recording.pb with the field table, 1 before it.
  int format_version = 3;
  /// The scenario as resolved when the run started (its name and windows), so that a report
  /// never parses scenario_text again. False as read from a recording made before it.
  bool has_scenario_summary = false;
  std::string scenario_name;
  std::vector<ScenarioWindow> scenario_windows;
  /// Each plant's link lengths [m] (dof values; empty if unknown, as in files made before
  /// them): the recording draws the arms' frames (/<side>/tf) from them.
  std::vector<double> master_length_m, slave_length_m;
};

/// The file a run directory's recording is in today, and the one it was in before MCAP.
inline constexpr const char* kFileName = "recording.mcap";
inline constexpr const char* kOldFileName = "recording.pb";
/// DIR/recording.mcap, or DIR/recording.pb if only that exists (a run made before MCAP).
std::string path_in(const std::string& dir);

/// Writes recording.mcap (docs/metrics.md#the-recording says which channel holds what). Not for
/// the real-time thread (it serializes and does file I/O).
class Writer {
 public:
  /// Creates the file and writes the header message, flushed at once (so even a run killed
  /// at its first step leaves a file that says what it was); throws std::runtime_error if it
  /// cannot.
  Writer(const std::string& path, const HeaderInfo& header);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// The step's messages, at log time t (ns on the session clock): its step record and state
  /// per side; its frames every 10 ms of log time; a safety event on a change of mode; a link
  /// sample when the sample in use is a new one.
  void write(const StepRecord& step);
  /// Writes out the chunk being filled (the OS may still cache it): a recorder calls it at
  /// least every 100 ms so that a SIGKILL loses no more.
  void flush();
  /// Writes the summary and footer and closes; the destructor does it too.
  void close();
  std::uint64_t bytes_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the older length-delimited recording.pb (format 2), which read() still reads: for the
/// tests of that reader and for comparing the formats' sizes. Same interface as Writer.
class LegacyWriter {
 public:
  LegacyWriter(const std::string& path, const HeaderInfo& header);
  ~LegacyWriter();
  LegacyWriter(const LegacyWriter&) = delete;
  LegacyWriter& operator=(const LegacyWriter&) = delete;
  void write(const StepRecord& step);
  void flush();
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
  /// What the reader found, one line: for MCAP the reader's account ("complete: ..." or
  /// "recovered N messages in C complete chunks up to log time ...; no summary or footer").
  std::string status;
};

/// Reads a whole recording, recording.mcap or the older recording.pb (told apart by the magic
/// at its start); throws std::runtime_error if the file is missing, is neither, or has no
/// header. A truncated tail (the writer killed) is reported in Contents, not thrown: an MCAP file
/// reads up to its last complete chunk. Format 1 recordings (old field names) read into the same
/// StepRecords; a side a file does not hold is marked absent (NaN values).
Contents read(const std::string& path);

}  // namespace teleop::recording

// Recording files (DESIGN.md section 10): a header, one record per control step, a footer.
#pragma once

#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace teleop::recording {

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
};

/// One control step with both sides; each vector holds dof values.
struct StepRecord {
  double t = 0.0;
  std::vector<double> qm, qs, dqm, dqs, em, es, dem, des, sm, ss, fm, fs, fh, fe;
  /// The sample in use, each direction: its age at use t - t_send (the paper's dT(t)) and its
  /// transport delay t_recv - t_send [s]; NaN where unknown (before the first sample).
  double dtm = 0.0, dts = 0.0, dtm_transport = 0.0, dts_transport = 0.0;
  double wm_norm = 0.0, ws_norm = 0.0;
  // Networked sides only (zero in teleop-sim): the incoming direction's sample in use.
  double dt_est_s = 0.0, dt_true_s = 0.0, offset_est_s = 0.0, lateness_s = 0.0;
  std::int64_t remote_seq = -1;
  // The safety layer (control::SafetyMode and LimitBit values) of each side.
  int mode_m = 0, mode_s = 0, limits_m = 0, limits_s = 0;
  /// In memory only (a merged networked run): whether each side has a record of this step; an
  /// absent side's values are NaN and the figures leave them out.
  bool has_master = true, has_slave = true;
  /// In memory only (a merged networked run): each direction's receiver's estimate of the
  /// transport delay of the sample in use (its dt_est_s) [s]; NaN elsewhere and before a sample.
  double dtm_est = std::numeric_limits<double>::quiet_NaN();
  double dts_est = std::numeric_limits<double>::quiet_NaN();
  /// Sizes every vector to dof (zeros).
  void resize(int dof);
};

/// One side's fields of a StepRecord (its own state, torques, errors, its incoming direction's
/// delays, its safety layer), so that code written once serves either side.
struct SideFields {
  std::vector<double> StepRecord::*q, StepRecord::*dq, StepRecord::*e, StepRecord::*de,
      StepRecord::*S, StepRecord::*F, StepRecord::*ext;
  double StepRecord::*age_in;        ///< the incoming direction's age at use (dts for the master)
  double StepRecord::*transport_in;  ///< its transport delay
  double StepRecord::*w_norm;
  int StepRecord::*mode, StepRecord::*limits;
  bool StepRecord::*present;
};
inline constexpr SideFields kMasterFields{
    &StepRecord::qm, &StepRecord::dqm, &StepRecord::em, &StepRecord::dem, &StepRecord::sm,
    &StepRecord::fm, &StepRecord::fh, &StepRecord::dts, &StepRecord::dts_transport,
    &StepRecord::wm_norm, &StepRecord::mode_m, &StepRecord::limits_m, &StepRecord::has_master};
inline constexpr SideFields kSlaveFields{
    &StepRecord::qs, &StepRecord::dqs, &StepRecord::es, &StepRecord::des, &StepRecord::ss,
    &StepRecord::fs, &StepRecord::fe, &StepRecord::dtm, &StepRecord::dtm_transport,
    &StepRecord::ws_norm, &StepRecord::mode_s, &StepRecord::limits_s, &StepRecord::has_slave};
inline const SideFields& side_fields(bool master) { return master ? kMasterFields : kSlaveFields; }

/// Copies one side's fields from `from` into `to` (and marks that side present).
inline void copy_side(const SideFields& f, const StepRecord& from, StepRecord& to) {
  for (std::vector<double> StepRecord::*v : {f.q, f.dq, f.e, f.de, f.S, f.F, f.ext}) to.*v = from.*v;
  to.*f.age_in = from.*f.age_in;
  to.*f.transport_in = from.*f.transport_in;
  to.*f.w_norm = from.*f.w_norm;
  to.*f.mode = from.*f.mode;
  to.*f.limits = from.*f.limits;
  to.*f.present = true;
}

/// Writes a recording. Not for the real-time thread (it serializes and does file I/O).
class Writer {
 public:
  /// Creates the file and writes the header; throws std::runtime_error if it cannot.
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
/// A truncated tail is reported in Contents, not thrown.
Contents read(const std::string& path);

}  // namespace teleop::recording

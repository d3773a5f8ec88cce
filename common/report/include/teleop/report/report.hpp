// The paper's figures (PNG via gnuplot) and a short Markdown report from per-run trajectory.csv.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace teleop::report {

/// A time window of the scenario or of the run (an operator's push, a contact, an outage, a safety
/// hold), drawn as a shaded band on every time plot of its run. Windows of one `kind` share a
/// colour and one legend entry; the colour is fixed for kinds that start with "operator",
/// "contact", "outage" and "hold".
struct EventWindow {
  double t0_s = 0.0, t1_s = 0.0;  ///< [s], t0_s <= t1_s
  std::string kind;               ///< legend text, e.g. "contact"
  /// A strip along the bottom of the plot instead of the full height: for the run's own states
  /// (a safety hold), which would otherwise blend with the scenario's windows.
  bool strip = false;
};

/// One run to show: its own colour in every figure, and one column of the metrics table.
///
/// `run_dir/trajectory.csv` is read by header name (never by position). It must hold a header
/// line and one row per sample (every 10 ms) with the columns of the field table
/// (docs/metrics.md#glossary), n = DOF >= 1 found from the `q_m_1, q_m_2, ...` columns present,
/// joints numbered from 1. Required: `t` [s]; `q_m_j, q_s_j` [rad]; `dq_m_j, dq_s_j` [rad/s];
/// `e_m_j, e_s_j` [rad]; `S_m_j, S_s_j` (read, not drawn); `tau_m_j, tau_s_j` and
/// `tau_ext_m_j, tau_ext_s_j` [N m]; `age_fwd`, `age_bwd` [s]; for a TDPA run (`controller`
/// "tdpa") also `energy_obs_m_j, energy_obs_s_j, energy_diss_m_j, energy_diss_s_j` [J]. The
/// table's other columns are optional; a file written before the table (`qm_1`, `Fh_1`, `dTm`,
/// ...) reads under the new names. Extra columns are ignored. Every field of a used column must
/// be a number (`nan`/`inf` allowed).
///
/// A wave-variable run (`controller` "wave") also needs `run_dir/wave_energy.csv`: a header line
/// with `t` [s] and `E_wave` [J], the wave channel's stored energy at every step, as
/// teleop-report writes it (metrics::RunOutputs); `nan` where it is not known.
struct RunInput {
  /// Shown in the legends, panel titles and as the metrics table's column header, e.g. "aftc" or
  /// "ftc". Runs are told apart by it: give each run its own.
  std::string label;
  /// The run's control law as its recording names it ("aftc", "ftc", "pd", "wave", "tdpa"; empty
  /// when not known). The laws' own figures draw the runs of their law only.
  std::string controller;
  /// Directory holding `trajectory.csv`.
  std::string run_dir;
  /// key -> value text, in display order (e.g. "rms_error_late_rad" -> "0.0123"). Rows of the
  /// table are the union of the runs' keys in order of first appearance; a key a run lacks is
  /// shown as "-".
  std::vector<std::pair<std::string, std::string>> metrics;
  /// Shaded bands on the time plots (see EventWindow); clipped to the x range.
  std::vector<EventWindow> events;
  /// The folder the run came from, shown in report.md's runs table (run_dir when empty).
  std::string source_dir;
  /// Warnings a reader must see (a side that ended early, deadline misses), listed at the top of
  /// report.md under the run's label.
  std::vector<std::string> notes;
  /// Marked on the |e| log-scale figure when finite: the start of the late window [s] and the
  /// settling tolerance [rad].
  double late_from_s = NAN, settle_tol_rad = NAN;
};

/// What write_report produced.
struct ReportResult {
  /// Paths of the PNG files written (out_dir joined with the file name), in this order:
  /// position_errors.png, error_log.png, velocity_errors.png (when every run has de_m_1),
  /// velocities.png, torques.png, tracking.png, delays.png, safety.png (when a run left plain
  /// control), wave_energy.png (when a run is a wave run), tdpa_energy.png (when a run is a TDPA
  /// run).
  std::vector<std::string> figures;
  /// Path of the Markdown report (out_dir/report.md).
  std::string report_md;
};

/// The colour of run `i` (0-based) in every figure: a fixed palette of 7 colours readable by
/// colour-blind readers ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9",
/// "#000000"); past the seventh run the colours repeat with another dash pattern
/// (run_dash(i)).
std::string run_color(std::size_t i);
/// The dash type (gnuplot `dt`) of run `i`'s curves: 1 (solid) for the first seven runs, 2 for
/// the next seven, and so on.
int run_dash(std::size_t i);

/// Draws the figures for any number of `runs` and writes into `out_dir` (created if missing).
/// Each run has its colour (run_color) in every figure and its label in the legends and titles.
/// Two kinds of figures:
///   - the runs compared on one plot: one panel per side (rows master, slave) and joint
///     (columns), each run a curve of its colour, the legend (the runs' labels) below the plot;
///   - one panel per run, where the curves of a run are compared with each other: the panels side
///     by side, at most 3 to a line (the next runs on the lines below, each run's rows kept
///     together), the panel's title in the run's colour.
/// Every figure shares the x range (the runs' whole span) and, per row, the y range. The files:
///   - `position_errors.png`: e_m_j (row "master") and e_s_j (row "slave") vs t, runs compared;
///   - `error_log.png`: |e_m_j| and |e_s_j| on a log scale, so that late errors of a few mrad
///     compare across runs (the late window's start and the tolerance marked when given);
///   - `velocity_errors.png`, `velocities.png`: de and dq the same way;
///   - `torques.png`: tau_m_j and tau_s_j, runs compared; tau_ext (the operator's, the
///     environment's) dashed in the run's colour, drawn only when some run has a non-zero value;
///   - `tracking.png`: a panel per run and joint, q_m blue solid and q_s red dotted vs t;
///   - `delays.png`: a panel per run, age_fwd and age_bwd vs t (the ages at use), delay_fwd and
///     delay_bwd when present (then the ages wide and half-transparent, the transport delays
///     dashed on top, both visible where they coincide); where a run has no ground truth at all (DDS-Security's full
///     protection: the shim cannot read the samples) the receivers' estimates delay_est_fwd,
///     delay_est_bwd instead, and the caption says why; a delay is left empty where it is nan
///     (before the first sample);
///   - `safety.png`: a panel per run, the safety modes, when some run left plain control;
///   - `wave_energy.png`: the wave runs compared: the channel's stored energy E_wave(t) from
///     wave_energy.csv (below 0: the channel put out energy it had not taken in);
///   - `tdpa_energy.png`: the TDPA runs compared, per port (side, joint): the observed energy
///     energy_obs (solid) and the energy its passivity controller dissipated, energy_diss
///     (dashed);
///   - `plots.gp`: the gnuplot script that drew them (run `gnuplot plots.gp` from out_dir to
///     redraw after editing it; data paths in it are relative to out_dir when possible; a comment
///     names each run's label and colour);
///   - `report.md`: `title`, the runs' notes, the metrics table (one column per run; numbers
///     rounded for people, strings unquoted, null as n/a, an object as one row per key), the
///     event windows of each run (kind, from, to; at most 10 of a kind, then how many more), the
///     figures embedded, and the runs with their colour and input folder.
/// Every panel is at least 720 px wide, wider when its title needs it; a figure is as wide as a
/// line of panels, wider when a word of its title would not fit; its title (`title`, then the
/// figure's caption) is wrapped onto as many lines as it needs, so that it is never cut. Every
/// time plot shades the events of the runs it draws.
/// Uses the `gnuplot` found on PATH with the pngcairo terminal when it exists, else png. Prints
/// nothing to stdout or stderr.
///
/// Not real-time safe (allocates, does file I/O, forks a process). Not meant to be called from
/// several threads at once with the same out_dir.
///
/// @throws std::runtime_error with a message naming the file and the problem when `runs` is empty,
///   a run directory or its trajectory.csv (or a wave run's wave_energy.csv) is missing, a required
///   column is missing (named), a field is not a number (file, line and column named), gnuplot is
///   not on PATH, or gnuplot fails (its stderr is quoted).
ReportResult write_report(const std::vector<RunInput>& runs, const std::string& out_dir,
                          const std::string& title);

}  // namespace teleop::report

// The figures' content: which curves each panel of each figure draws, from the runs' columns.
// Two layouts: the runs compared on one plot (a panel per side and joint, a curve per run in its
// colour), and a panel per run where a run's own curves are compared (q_m with q_s, the delays).
#include "figures.hpp"

#include <algorithm>
#include <functional>
#include <utility>

namespace teleop::report {
namespace {

// Okabe-Ito, readable for colour-blind readers (its yellow left out: too pale on white).
constexpr const char* kRunColors[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                      "#E69F00", "#56B4E9", "#000000"};
constexpr std::size_t kRunColorCount = sizeof kRunColors / sizeof kRunColors[0];
// The dash types of the runs' own curves, a new one each time the colours come round again:
// solid, dash-dot, dash-dot-dot, dotted (dashed, 2, is the second quantity of a panel).
constexpr int kRunDashes[] = {1, 4, 5, 3};

}  // namespace

std::string run_color(std::size_t i) { return kRunColors[i % kRunColorCount]; }

int run_dash(std::size_t i) {
  return kRunDashes[(i / kRunColorCount) % (sizeof kRunDashes / sizeof kRunDashes[0])];
}

}  // namespace teleop::report

namespace teleop::report::detail {
namespace {

// A run's own curve, and its second quantity (tau_ext beside tau): thinner, dashed.
std::string run_style(std::size_t r) {
  return "lw 1.5 dt " + std::to_string(run_dash(r)) + " lc rgb '" + run_color(r) + "'";
}
std::string run_second_style(std::size_t r) { return "lw 1 dt 2 lc rgb '" + run_color(r) + "'"; }

// The style of a legend line that explains a line style, in no run's colour.
constexpr const char* kKeySolid = "lw 1.5 lc rgb '#444444'";
constexpr const char* kKeyDashed = "lw 1 dt 2 lc rgb '#444444'";

const char* side_name(char side) { return side == 'm' ? "master" : "slave"; }

std::vector<std::size_t> all_runs(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

std::vector<std::size_t> runs_of_law(const std::vector<RunInput>& runs, const char* law) {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].controller == law) v.push_back(i);
  return v;
}

// The curve of run r's `column` in its colour, its label the legend.
Curve run_curve(const std::vector<RunInput>& runs, std::size_t r, std::string column,
                std::string file = "") {
  return {r, std::move(file), std::move(column), run_label(runs[r], r), true, run_style(r), false};
}

// The runs compared: one row per side, one panel per joint (up to the largest DOF of `which`);
// in each panel the curves `curves_of(r, side, j)` of every run r of `which` that has joint j.
using CurvesOf = std::function<std::vector<Curve>(std::size_t r, char side, std::size_t j)>;

Figure compare_by_port(const std::vector<Trajectory>& trs, const std::vector<std::size_t>& which,
                       std::string file, std::string caption,
                       const std::function<std::string(char)>& ylabel, const CurvesOf& curves_of) {
  Figure fig{std::move(file), std::move(caption), {}, {}};
  std::size_t max_dof = 0;
  for (const std::size_t r : which) max_dof = std::max(max_dof, trs[r].dof);
  for (const char side : {'m', 's'}) {
    Row row;
    row.ylabel = ylabel(side);
    for (std::size_t j = 1; j <= max_dof; ++j) {
      Panel p;
      p.title = std::string(side_name(side)) + ", joint " + std::to_string(j);
      for (const std::size_t r : which) {
        if (j > trs[r].dof) continue;
        for (Curve& c : curves_of(r, side, j)) p.curves.push_back(std::move(c));
      }
      p.present = !p.curves.empty();
      row.panels.push_back(std::move(p));
    }
    fig.rows.push_back(std::move(row));
  }
  return fig;
}

// `prefix_side_j` of every run, compared per side and joint.
Figure compare_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                      std::string file, std::string caption, const std::string& prefix,
                      const std::string& sym, const std::string& unit) {
  return compare_by_port(
      trs, all_runs(runs.size()), std::move(file), std::move(caption),
      [&](char side) { return sym + "_" + side + " [" + unit + "]"; },
      [&](std::size_t r, char side, std::size_t j) {
        return std::vector<Curve>{run_curve(runs, r, joint_column(prefix + "_" + side, j))};
      });
}

// |e| of every joint on a log scale: the late errors (a few mrad) stay visible beside the first
// seconds' (tenths of a rad), and the runs' late levels compare at a glance.
Figure error_log_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  Figure fig = compare_figure(runs, trs, "error_log.png",
                              "Position errors |e_m|, |e_s|, log scale (dotted: the late window's "
                              "start; dashed: the settling tolerance)",
                              "e", "e", "rad");
  for (Row& row : fig.rows) {
    row.log_y = true;
    row.ylabel = "|" + row.ylabel.substr(0, row.ylabel.find(' ')) + "| [rad]";
    for (Panel& p : row.panels)
      for (Curve& c : p.curves) c.abs = true;
  }
  return fig;
}

Figure torques_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  // The external torque acting on a side: the operator's on the master, the environment's on
  // the slave. Drawn for every run in a side's row when any run has it non-zero there, so that
  // the panels stay comparable.
  bool draw_ext[2] = {false, false};
  for (const Trajectory& tr : trs) {
    for (std::size_t j = 1; j <= tr.dof; ++j) {
      draw_ext[0] = draw_ext[0] || tr.stats_of(joint_column("tau_ext_m", j)).any_nonzero;
      draw_ext[1] = draw_ext[1] || tr.stats_of(joint_column("tau_ext_s", j)).any_nonzero;
    }
  }
  Figure fig = compare_by_port(
      trs, all_runs(runs.size()), "torques.png",
      "Control torques tau_m, tau_s (dashed: tau_ext, the operator's on the master, the "
      "environment's on the slave)",
      [](char side) { return std::string("{/Symbol t}_") + side + " [N m]"; },
      [&](std::size_t r, char side, std::size_t j) {
        std::vector<Curve> c = {run_curve(runs, r, joint_column(std::string("tau_") + side, j))};
        if (draw_ext[side == 'm' ? 0 : 1])
          c.push_back({r, "", joint_column(std::string("tau_ext_") + side, j), "", false,
                       run_second_style(r), false});
        return c;
      });
  for (std::size_t k = 0; k < fig.rows.size(); ++k) {
    if (!draw_ext[k]) continue;
    const char side = k == 0 ? 'm' : 's';
    for (Panel& p : fig.rows[k].panels)
      p.keys.push_back({std::string("{/Symbol t}_{ext,") + side + "}", kKeyDashed});
  }
  return fig;
}

// A panel per run in every row; the panel's title in the run's colour.
Panel run_panel(const std::vector<RunInput>& runs, std::size_t r, const std::string& what) {
  Panel p;
  p.present = true;
  p.title = run_label(runs[r], r) + ": " + what;
  p.title_color = run_color(r);
  return p;
}

Figure tracking_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  Figure fig{"tracking.png", "Position tracking q_m (blue, solid) vs q_s (red, dotted)", {}, {}};
  std::size_t max_dof = 0;
  for (const Trajectory& tr : trs) max_dof = std::max(max_dof, tr.dof);
  for (std::size_t j = 1; j <= max_dof; ++j) {
    const std::string js = std::to_string(j);
    Row row;
    row.ylabel = "q_" + js + " [rad]";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      Panel p = run_panel(runs, r, "joint " + js);
      p.present = j <= trs[r].dof;
      if (p.present) {
        p.curves.push_back(
            {r, "", joint_column("q_m", j), "q_{m," + js + "}", false, "lw 2 lc rgb '#0000FF'"});
        p.curves.push_back({r, "", joint_column("q_s", j), "q_{s," + js + "}", false,
                            "lw 2 dt 3 lc rgb '#FF0000'"});
      }
      row.panels.push_back(std::move(p));
    }
    fig.rows.push_back(std::move(row));
  }
  return fig;
}

// One row, a panel per run with the curves `curves` (their `run` set to the panel's).
Figure per_run_row_figure(const std::vector<RunInput>& runs, std::string file, std::string caption,
                          const std::string& ylabel, const std::string& panel_title,
                          const std::vector<Curve>& curves) {
  Figure fig{std::move(file), std::move(caption), {}, {}};
  Row row;
  row.ylabel = ylabel;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    Panel p = run_panel(runs, r, panel_title);
    p.curves = curves;
    for (Curve& c : p.curves) c.run = r;
    row.panels.push_back(std::move(p));
  }
  fig.rows.push_back(std::move(row));
  return fig;
}

// The two delays of the sample in use, never under one name: its age at use (t - t_send, the
// paper's ΔT(t)) and its transport delay (t_recv - t_send; optional columns, drawn when every run
// has them). Under the paper channel they coincide, and the age never falls below the delay, so
// one line would hide the other: the age is a wide, half-transparent line drawn first, the
// transport delay a thin dashed line in a darker shade of the same colour on top of it, both
// visible where they coincide. Without the transport delay the ages are plain solid lines. Both
// are nan before the first sample, so the plot stays empty there.
// A run whose delays hold no number at all has no ground truth (under DDS-Security's full
// protection the shim cannot read the samples): its panel draws the receivers' estimates
// (optional columns delay_est_fwd, delay_est_bwd) instead, and the caption says why.
Figure delays_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                     bool with_transport) {
  // gnuplot's #AARRGGBB: AA is the transparency, 0x80 half.
  const char* age_fwd = with_transport ? "lw 5 lc rgb '#800072B2'" : "lw 1.5 lc rgb '#0072B2'";
  const char* age_bwd = with_transport ? "lw 5 lc rgb '#80D55E00'" : "lw 1.5 lc rgb '#D55E00'";
  std::vector<Curve> curves = {
      {0, "", "age_fwd", "fwd (master to slave): age at use", false, age_fwd},
      {0, "", "age_bwd", "bwd (slave to master): age at use", false, age_bwd}};
  if (with_transport) {
    curves.push_back(
        {0, "", "delay_fwd", "fwd: transport delay", false, "lw 1.5 dt 2 lc rgb '#00304D'"});
    curves.push_back(
        {0, "", "delay_bwd", "bwd: transport delay", false, "lw 1.5 dt 2 lc rgb '#6B2F00'"});
  }
  const std::vector<Curve> estimates = {
      {0, "", "delay_est_fwd", "fwd: estimated delay", false, "lw 1.5 lc rgb '#0072B2'"},
      {0, "", "delay_est_bwd", "bwd: estimated delay", false, "lw 1.5 lc rgb '#D55E00'"}};
  Figure fig =
      per_run_row_figure(runs, "delays.png",
                         with_transport ? "Delays: age at use (wide, light), transport delay "
                                          "(dashed, dark, on top)"
                                        : "Delays: age at use",
                         "delay [s]", "delays", curves);
  std::string missing;
  bool estimated = false;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    Panel& p = fig.rows[0].panels[r];
    std::vector<Curve> kept;
    for (const Curve& c : p.curves)
      if (trs[r].stats_of(c.column).has_finite()) kept.push_back(c);
    if (kept.size() < p.curves.size())
      missing += (missing.empty() ? "" : ", ") + run_label(runs[r], r);
    if (kept.empty()) {
      for (Curve c : estimates) {
        if (trs[r].has(c.column) && trs[r].stats_of(c.column).has_finite()) {
          c.run = r;
          kept.push_back(c);
          estimated = true;
        }
      }
      if (!kept.empty()) p.title = run_label(runs[r], r) + ": delays, estimated";
    }
    p.curves = kept;
    p.present = !kept.empty();
  }
  if (!missing.empty()) {
    fig.caption += " (" + missing +
                   ": no ground truth where the shim could not read the samples, as under "
                   "DDS-Security's full protection" +
                   (estimated ? "; the receivers' estimates delay_est are drawn instead)" : ")");
  }
  return fig;
}

// The safety layer's mode per side, for runs where it ever left plain control.
Figure safety_figure(const std::vector<RunInput>& runs) {
  return per_run_row_figure(runs, "safety.png", "Safety mode: 0 control, 1 hold, 2 resuming",
                            "mode", "safety mode",
                            {{0, "", "mode_m", "master", false, "lw 2 lc rgb '#0072B2'"},
                             {0, "", "mode_s", "slave", false, "lw 2 dt 2 lc rgb '#D55E00'"}});
}

// "Drawn for the <law> runs only: a, b." for report.md.
std::string law_note(const std::vector<RunInput>& runs, const std::vector<std::size_t>& which,
                     const std::string& law) {
  std::string names;
  for (const std::size_t r : which) names += (names.empty() ? "" : ", ") + run_label(runs[r], r);
  return "Drawn for the " + law + " runs only: " + names + ".";
}

// The wave runs compared: the channel's stored energy, summed over every step (wave_energy.csv).
Figure wave_energy_figure(const std::vector<RunInput>& runs,
                          const std::vector<std::size_t>& which) {
  Figure fig{"wave_energy.png",
             "Wave variables: the channel's stored energy E(t), summed over every step (below 0: "
             "the channel gave out energy it had not taken in)",
             {},
             {}};
  Row row;
  row.ylabel = "E_{wave} [J]";
  Panel p;
  p.present = true;
  p.title = "wave channel, both directions and all joints";
  for (const std::size_t r : which)
    p.curves.push_back(run_curve(runs, r, "E_wave", kWaveEnergyFile));
  row.panels.push_back(std::move(p));
  fig.rows.push_back(std::move(row));
  fig.note = law_note(runs, which, "wave-variable") +
             " E(t) = sum over the steps k up to t of h sum over the joints j of (u_j^2 - "
             "v_in,j^2 at the master + v_j^2 - u_in,j^2 at the slave) / 2, h the control step, "
             "from every step of the recording.";
  return fig;
}

// The TDPA runs compared per port (side, joint): observed energy solid, dissipated dashed.
Figure tdpa_energy_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                          const std::vector<std::size_t>& which) {
  Figure fig = compare_by_port(
      trs, which, "tdpa_energy.png",
      "TDPA: observed energy E_obs per port (solid; below 0: the port put out energy) and the "
      "energy its passivity controller dissipated, E_diss (dashed)",
      [](char side) { return std::string("energy, ") + side_name(side) + " [J]"; },
      [&](std::size_t r, char side, std::size_t j) {
        const std::string s(1, side);
        return std::vector<Curve>{
            run_curve(runs, r, joint_column("energy_obs_" + s, j)),
            {r, "", joint_column("energy_diss_" + s, j), "", false, run_second_style(r), false}};
      });
  for (Row& row : fig.rows) {
    for (Panel& p : row.panels) {
      p.keys.push_back({"E_{obs}", kKeySolid});
      p.keys.push_back({"E_{diss}", kKeyDashed});
    }
  }
  fig.note = law_note(runs, which, "TDPA") +
             " A port is one joint of one side: energy_obs_side_j and energy_diss_side_j of "
             "trajectory.csv.";
  return fig;
}

}  // namespace

std::vector<std::size_t> Panel::runs() const {
  std::vector<std::size_t> v;
  for (const Curve& c : curves)
    if (std::find(v.begin(), v.end(), c.run) == v.end()) v.push_back(c.run);
  return v;
}

std::string run_label(const RunInput& run, std::size_t i) {
  return run.label.empty() ? "run " + std::to_string(i + 1) : run.label;
}

std::vector<Figure> figures_for(const std::vector<RunInput>& runs,
                                const std::vector<Trajectory>& trs) {
  std::vector<Figure> figs;
  figs.push_back(compare_figure(runs, trs, "position_errors.png", "Position errors e_m, e_s", "e",
                                "e", "rad"));
  figs.push_back(error_log_figure(runs, trs));
  // Velocity errors (the controller's e-dot) are optional columns de_m_*, de_s_* (not in the
  // oldest files).
  bool all_have_de = true;
  for (const Trajectory& tr : trs) all_have_de = all_have_de && tr.has("de_m_1");
  if (all_have_de) {
    figs.push_back(compare_figure(runs, trs, "velocity_errors.png",
                                  "Velocity errors de_m, de_s (as the controllers used them)", "de",
                                  "de", "rad/s"));
  }
  figs.push_back(compare_figure(runs, trs, "velocities.png", "Joint velocities dq_m, dq_s", "dq",
                                "dq", "rad/s"));
  figs.push_back(torques_figure(runs, trs));
  figs.push_back(tracking_figure(runs, trs));
  bool all_have_transport = true;
  for (const Trajectory& tr : trs)
    all_have_transport = all_have_transport && tr.has("delay_fwd") && tr.has("delay_bwd");
  figs.push_back(delays_figure(runs, trs, all_have_transport));
  bool all_have_mode = true, any_hold = false;
  for (const Trajectory& tr : trs) {
    all_have_mode = all_have_mode && tr.has("mode_m") && tr.has("mode_s");
    if (all_have_mode)
      any_hold = any_hold || tr.stats_of("mode_m").any_nonzero || tr.stats_of("mode_s").any_nonzero;
  }
  if (all_have_mode && any_hold) figs.push_back(safety_figure(runs));
  // The laws' own quantities, for the runs of the law only.
  if (const std::vector<std::size_t> wave = runs_of_law(runs, kWaveLaw); !wave.empty())
    figs.push_back(wave_energy_figure(runs, wave));
  if (const std::vector<std::size_t> tdpa = runs_of_law(runs, kTdpaLaw); !tdpa.empty())
    figs.push_back(tdpa_energy_figure(runs, trs, tdpa));
  return figs;
}

}  // namespace teleop::report::detail

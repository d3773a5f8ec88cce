// The recording header of a run, one builder for teleop-sim and the sides.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/core/version.hpp"
#include "teleop/recording/recording.hpp"

namespace teleop::metrics {

/// The scenario's time windows, as the report shades them: the operator's pushes ("operator"),
/// the contacts ("contact (passive)", "contact (non-passive)") and the links' outages
/// ("outage, forward", "outage, backward"), in that order.
inline std::vector<recording::ScenarioWindow> scenario_windows(const config::Scenario& sc) {
  std::vector<recording::ScenarioWindow> ev;
  for (const auto& w : sc.op.torque) ev.push_back({w.t_start_s, w.t_end_s, "operator"});
  for (const auto& w : sc.op.impedance) ev.push_back({w.t_start_s, w.t_end_s, "operator"});
  for (const auto& w : sc.environment.passive)
    ev.push_back({w.t_start_s, w.t_end_s, "contact (passive)"});
  for (const auto& w : sc.environment.torque)
    ev.push_back({w.t_start_s, w.t_end_s, "contact (non-passive)"});
  for (const auto& [dir, link] : {std::pair{"forward", &sc.network.forward.link},
                                  std::pair{"backward", &sc.network.backward.link}}) {
    if (link->outage.duration_s > 0.0) {
      ev.push_back({link->outage.start_s, link->outage.start_s + link->outage.duration_s,
                    std::string("outage, ") + dir});
    }
  }
  return ev;
}

/// The header for a run of `sc` by `producer` ("teleop-sim", "teleop-master", ...): the scenario,
/// its controller, step and metric settings, this build's version; seed = the forward link's,
/// start 0 (the sides set both to theirs); the scenario as resolved (its name and
/// scenario_windows), which the report reads instead of parsing the scenario text again.
inline recording::HeaderInfo recording_header(const config::Scenario& sc,
                                              const std::string& producer) {
  recording::HeaderInfo h;
  h.software_version = kVersion;
  h.producer = producer;
  h.scenario_path = sc.source_path;
  h.scenario_text = sc.text;
  h.controller = config::to_string(sc.controller);
  h.dof = sc.dof;
  h.step_s = sc.simulation.step_s;
  h.seed = sc.network.forward.link.seed;
  h.late_from_s = sc.metrics.late_from_s;
  h.settle_tol_rad = sc.metrics.settle_tol_rad;
  h.bound_limit = sc.metrics.bound_limit;
  h.log_period_s = sc.simulation.log_period_s;
  h.has_scenario_summary = true;
  h.scenario_name = sc.name;
  h.scenario_windows = scenario_windows(sc);
  h.master_length_m = config::side_config(sc, Side::kMaster).plant.length_m;
  h.slave_length_m = config::side_config(sc, Side::kSlave).plant.length_m;
  return h;
}

}  // namespace teleop::metrics

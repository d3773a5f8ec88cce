// The recording header of a run, one builder for teleop-sim and the sides.
#pragma once

#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/core/version.hpp"
#include "teleop/recording/recording.hpp"

namespace teleop::metrics {

/// The header for a run of `sc` by `producer` ("teleop-sim", "teleop-master", ...): the scenario,
/// its controller, step and metric settings, this build's version; seed = the forward link's,
/// start 0 (the sides set both to theirs).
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
  return h;
}

}  // namespace teleop::metrics

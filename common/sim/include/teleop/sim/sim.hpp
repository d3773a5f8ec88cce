// The offline closed loop (docs/design.md#the-simulator): both sides, the same controller, plant
// and scenario code as the processes, the channel in memory, deterministic for a seed.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/core/version.hpp"
#include "teleop/metrics/metrics.hpp"

namespace teleop::sim {

struct SimOptions {
  std::string out_dir;                ///< recording.mcap, trajectory.csv, metrics.json
  std::optional<std::uint64_t> seed;  ///< overrides the network seeds (forward N, backward N+1)
  /// Called now and then with (simulated t, duration); may print progress. Optional.
  std::function<void(double, double)> progress;
  std::string software_version = kVersion;
  /// When set and it becomes true (a signal handler), the loop stops at the next check (every
  /// 1000 steps) and the outputs are closed complete for the steps run so far.
  const std::atomic<bool>* stop = nullptr;
};

struct SimResult {
  metrics::Metrics metrics;
  double wall_s = 0.0;       ///< wall-clock time of the loop
  bool interrupted = false;  ///< SimOptions::stop ended the run early
  /// "the slave faulted at t = 0.002 s: ..." when a side's supervisor refused a non-finite or
  /// absurd torque or state (docs/safety.md); "" otherwise.
  std::string fault;
  std::string recording_path, trajectory_path, metrics_path;
};

/// Runs the scenario with scenario.controller on both sides. Throws ConfigError on a config the
/// controllers reject, std::runtime_error when an output cannot be written.
SimResult run(const config::Scenario& scenario, const SimOptions& options);

/// Network seeds after applying an override: every random stream of the forward link follows
/// `seed`, of the backward link seed + 1 (netem::reseed: loss, duplication, regime switching, the
/// delay model's and each regime's noise); with shared noise the backward delay model takes
/// `seed`.
void apply_seed(config::Scenario& scenario, std::uint64_t seed);

}  // namespace teleop::sim

// The offline closed loop (docs/design.md#the-simulator): both sides, the same controller, plant
// and scenario code as the processes, the channel in memory, deterministic for a seed.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/core/version.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/scenario/console.hpp"

namespace teleop::sim {

/// A recorded live session's console input (docs/controller.md#replaying-a-session): what the
/// networked master's step was handed at each step k, as its recording holds it (op_in,
/// op_flags, op_age), to hand a replay's master the same input at the same k.
struct OperatorReplay {
  struct Step {
    recording::Joints q_ref{};  ///< op_in: the newest input's reference, as received
    bool received = false;      ///< op_age finite: an input had arrived
    bool engaged = false;       ///< op_flags bit 2
    bool stop = false;          ///< op_flags bit 4 (stop pressed; the latch is the coupling's)
    double age_s = 0.0;         ///< op_age (meaningful when received)
  };
  std::string path;              ///< the recording file read
  recording::HeaderInfo header;  ///< its header (the scenario it ran, dof, step)
  double step_s = 0.001;
  /// steps[i] is the input at step k = first_k + i (a networked side's first step may be > 0:
  /// its recording's t is k h on the session's step grid).
  long first_k = 0;
  std::vector<Step> steps;
  long gaps = 0;      ///< steps missing from the recording, filled from the one before (aged)
  long received = 0;  ///< steps with an input (op_age finite)

  /// The input at step k: before the recording's first step none has arrived; past its last
  /// (or over a gap) the last one held, its age growing by h a step (it goes stale).
  template <int N>
  scenario::ConsoleInput<N> at(long k) const noexcept {
    scenario::ConsoleInput<N> in;
    if (steps.empty() || k < first_k) return in;
    const long last = first_k + static_cast<long>(steps.size()) - 1;
    const Step& s = steps[static_cast<std::size_t>(std::min(k, last) - first_k)];
    if (!s.received) return in;
    in.received = true;
    for (int j = 0; j < N; ++j) in.q_ref(j) = s.q_ref[static_cast<std::size_t>(j)];
    in.engaged = s.engaged;
    in.stop = s.stop;
    in.age_s = s.age_s + (k > last ? static_cast<double>(k - last) * step_s : 0.0);
    return in;
  }
  /// The session's length: (last step + 1) h.
  double duration_s() const noexcept {
    return static_cast<double>(first_k + static_cast<long>(steps.size())) * step_s;
  }
};

/// Reads RUN: a recording file, a side's run directory (RUN/recording.mcap) or a pair's
/// (RUN/master/recording.mcap). Throws ConfigError (exit 2) naming the problem when it is not a
/// master's recording with the console's fields (a slave's, a recording without a console,
/// one in which no input ever arrived); std::runtime_error when it cannot be read.
OperatorReplay load_operator_replay(const std::string& run);

/// Throws ConfigError when the scenario cannot replay it: no operator.console, another dof or
/// step.
void check_operator_replay(const OperatorReplay& replay, const config::Scenario& scenario);

struct SimOptions {
  std::string out_dir;                ///< recording.mcap, trajectory.csv, metrics.json
  std::optional<std::uint64_t> seed;  ///< overrides the network seeds (forward N, backward N+1)
  /// Called now and then with (simulated t, duration); may print progress. Optional.
  std::function<void(double, double)> progress;
  std::string software_version = kVersion;
  /// When set and it becomes true (a signal handler), the loop stops at the next check (every
  /// 1000 steps) and the outputs are closed complete for the steps run so far.
  const std::atomic<bool>* stop = nullptr;
  /// When set, the master's console input at each step comes from this recorded session
  /// (check_operator_replay() first); it must outlive run().
  const OperatorReplay* operator_replay = nullptr;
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

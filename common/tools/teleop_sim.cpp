// teleop-sim: both sides in one process, faster than real time, deterministic for a seed.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "teleop/cli/cli.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/core/log.hpp"
#include "teleop/sim/sim.hpp"

namespace {

namespace log = teleop::log;

constexpr const char* kProg = "teleop-sim";

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct Args {
  teleop::cli::ScenarioOptions scenario;
  std::string out_dir;
  std::uint64_t seed = 0;
  CLI::Option* seed_opt = nullptr;
  bool quiet = false;
  std::string operator_from;  ///< --operator-from RUN: a recorded session's console input
};

void add_options(CLI::App& app, Args& a) {
  teleop::cli::add_scenario_options(app, a.scenario);
  teleop::cli::add_network_option(app, a.scenario, "); its problems are reported with FILE's path");
  a.seed_opt = app.add_option("--seed", a.seed, "network noise seed (forward N, backward N+1)");
  teleop::cli::add_duration_option(app, a.scenario);
  app.add_option("--out", a.out_dir, "output directory (default out/sim/<scenario>-<controller>)");
  app.add_flag("-q,--quiet", a.quiet, "no progress or summary on stderr");
  app.add_option("--operator-from", a.operator_from,
                 "replay a recorded session's console input (RUN: a networked master's run "
                 "directory, a pair's, or its recording.mcap) on the master, open loop, with this "
                 "run's law and network; the scenario is --scenario's, else the one the "
                 "recording ran; the duration the session's unless --duration "
                 "(docs/controller.md#replaying-a-session)");
  // With --operator-from the scenario may come from the recording.
  app.get_option("--scenario")->required(false);
}

// Progress only on runs longer than a second, at most twice a second; on a terminal one line
// rewritten in place.
std::function<void(double, double)> progress_line(bool tty) {
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  return [=](double t, double total) mutable {
    const auto now = std::chrono::steady_clock::now();
    if (now - start < std::chrono::seconds(1) || now - last < std::chrono::milliseconds(500)) {
      return;
    }
    last = now;
    log::raw("%steleop-sim: t = %.1f / %.1f s (%.0f%%)%s", tty ? "\r" : "", t, total,
             100.0 * t / total, tty ? "" : "\n");
  };
}

void print_summary(const teleop::config::Scenario& sc, const Args& a,
                   const teleop::sim::SimResult& r, bool tty) {
  const teleop::metrics::Metrics& m = r.metrics;
  using teleop::metrics::figure_text;
  log::raw(
      "%steleop-sim: %s %s, %.1f s simulated in %.3f s (%.0fx real time)%s\n"
      "  bounded %s, rms_error_late %s (t >= %g s), max_error_late %s, "
      "peak torque %.4g N m, torque TV %.4g N m/s\n"
      "  wrote %s\n",
      tty ? "\r" : "", sc.name.empty() ? a.scenario.scenario_path.c_str() : sc.name.c_str(),
      teleop::config::to_string(sc.controller), m.duration_s, r.wall_s,
      r.wall_s > 0 ? m.duration_s / r.wall_s : 0.0,
      r.interrupted ? ", INTERRUPTED by a signal" : "", m.bounded ? "yes" : "NO",
      figure_text(m.rms_error_late_rad, "%.4g rad").c_str(), m.late_from_s,
      figure_text(m.max_error_late_rad, "%.4g rad").c_str(), m.peak_torque_nm,
      m.torque_tv_rate_nm_per_s, a.out_dir.c_str());
}

// --operator-from: the recording's session, and the scenario to replay it in (--scenario's, else
// the one it ran, with --network, --controller and --duration applied); says which on stderr.
teleop::config::Scenario replay_scenario(const Args& a, const teleop::sim::OperatorReplay& r) {
  namespace config = teleop::config;
  config::Scenario sc;
  if (!a.scenario.scenario_path.empty()) {
    sc = teleop::cli::load_scenario(a.scenario, kProg);
    log::info(kProg, "replaying %s's console input (%ld steps from t = %g s) in %s (--scenario)",
              r.path.c_str(), static_cast<long>(r.steps.size()),
              static_cast<double>(r.first_k) * r.step_s, a.scenario.scenario_path.c_str());
  } else {
    if (r.header.scenario_text.empty())
      throw teleop::ConfigError(r.path + ": its header holds no scenario text: give --scenario");
    const std::string source = r.path + " (the scenario it ran)";
    sc = a.scenario.network_path.empty()
             ? config::parse_scenario(r.header.scenario_text, source)
             : config::parse_scenario(r.header.scenario_text, source,
                                      config::load_network_override(a.scenario.network_path));
    if (!a.scenario.controller.empty())
      config::parse_controller(a.scenario.controller, sc.controller);
    for (const std::string& w : config::law_warnings(sc)) log::warn(kProg, "%s", w.c_str());
    log::info(kProg,
              "replaying %s's console input (%ld steps from t = %g s) in the scenario it ran "
              "(%s, from the recording's header; --scenario to use another)",
              r.path.c_str(), static_cast<long>(r.steps.size()),
              static_cast<double>(r.first_k) * r.step_s,
              sc.name.empty() ? "unnamed" : sc.name.c_str());
  }
  if (a.scenario.duration_s > 0) {
    sc.simulation.duration_s = a.scenario.duration_s;
  } else {
    sc.simulation.duration_s = r.duration_s();
    log::info(kProg,
              "duration %g s, the session's (--duration for another; past it the input "
              "goes stale)",
              sc.simulation.duration_s);
  }
  if (r.gaps > 0)
    log::warn(kProg, "%s misses %ld steps: each replays the input before it, aged by a step",
              r.path.c_str(), r.gaps);
  teleop::sim::check_operator_replay(r, sc);
  return sc;
}

int simulate(Args& a) {
  std::optional<teleop::sim::OperatorReplay> replay;
  if (!a.operator_from.empty()) {
    replay = teleop::sim::load_operator_replay(a.operator_from);
  } else if (a.scenario.scenario_path.empty()) {
    throw teleop::ConfigError("teleop-sim: --scenario is required (or --operator-from RUN)");
  }
  const teleop::config::Scenario sc =
      replay ? replay_scenario(a, *replay) : teleop::cli::load_scenario(a.scenario, kProg);
  if (a.out_dir.empty()) {
    const std::string stem = a.scenario.scenario_path.empty()
                                 ? sc.name
                                 : std::filesystem::path(a.scenario.scenario_path).stem().string();
    a.out_dir = std::string(replay ? "out/sim/replay-" : "out/sim/") + stem + "-" +
                teleop::config::to_string(sc.controller);
  }
  teleop::sim::SimOptions opt;
  if (replay) opt.operator_replay = &*replay;
  opt.out_dir = a.out_dir;
  opt.stop = &g_stop;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (*a.seed_opt) opt.seed = a.seed;
  const bool tty = isatty(STDERR_FILENO) != 0;
  if (!a.quiet) opt.progress = progress_line(tty);
  const teleop::sim::SimResult r = teleop::sim::run(sc, opt);
  if (!a.quiet) print_summary(sc, a, r, tty);
  // A side that faulted (its torque or state not finite or absurd): said with --quiet too, last.
  if (!r.fault.empty()) {
    log::error(kProg, "%s; the run %s", r.fault.c_str(),
               r.metrics.bounded ? "went on in the safe hold" : "diverged and stopped there");
    return 1;
  }
  // Interrupted, an empty late window is expected: the summary said why.
  if (!r.interrupted) {
    for (const std::string& w : teleop::metrics::empty_figure_warnings(r.metrics))
      log::warn(kProg, "%s", w.c_str());
  }
  if (r.interrupted) return 130;  // the summary said so; the outputs hold the steps run
  return r.metrics.bounded ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-sim: runs master and slave (plant + AFTC or FTC) in one process, faster than real\n"
      "time, over the scenario's network channel (network.channel): PAPER, the paper's jittering\n"
      "delays read at the receiver (t - dT(t), interpolated), or PACKET, each sample its own\n"
      "delay, loss and duplication as on the wire, the newest kept (and the per-packet fates\n"
      "written to packets_forward.csv / packets_backward.csv, replayable with trace_file).\n"
      "Writes recording.mcap, trajectory.csv and metrics.json into --out. Same scenario and seed\n"
      "give byte-identical outputs. --operator-from RUN replays a recorded live session's\n"
      "console input on the master, open loop, with any law and network."};
  Args a;
  add_options(app, a);
  if (const std::optional<int> code = teleop::cli::parse(app, argc, argv)) return *code;
  return teleop::cli::run(kProg, [&] { return simulate(a); });
}

// teleop-sim: both sides in one process, faster than real time, deterministic for a seed.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "teleop/config/scenario.hpp"
#include "teleop/sim/sim.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-sim: runs master and slave (plant + AFTC or FTC) in one process, faster than real\n"
      "time, over the scenario's network channel (network.channel): PAPER, the paper's jittering\n"
      "delays read at the receiver (t - dT(t), interpolated), or PACKET, each sample its own\n"
      "delay, loss and duplication as on the wire, the newest kept (and the per-packet fates\n"
      "written to packets_forward.csv / packets_backward.csv, replayable with trace_file).\n"
      "Writes recording.pb, trajectory.csv and metrics.json into --out. Same scenario and seed\n"
      "give byte-identical outputs."};
  std::string scenario_path, controller_text, out_dir;
  std::uint64_t seed = 0;
  bool quiet = false;
  app.add_option("--scenario", scenario_path, "scenario file (Protobuf text format)")->required();
  app.add_option("--controller", controller_text, "aftc or ftc (default: the scenario's)")
      ->check(CLI::IsMember({"aftc", "ftc"}));
  std::string network_path;
  app.add_option("--network", network_path,
                 "replace the scenario's network block with FILE's: Protobuf text holding one\n"
                 "`network { ... }` block as in a scenario file (a relative trace_file is\n"
                 "resolved against FILE's directory); its problems are reported with FILE's path")
      ->type_name("FILE");
  auto* seed_opt = app.add_option("--seed", seed, "network noise seed (forward N, backward N+1)");
  double duration = 0.0;
  app.add_option("--duration", duration, "override the scenario's duration [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", out_dir, "output directory (default out/sim/<scenario>-<controller>)");
  app.add_flag("-q,--quiet", quiet, "no progress or summary on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    teleop::config::Scenario sc = teleop::config::load_scenario(scenario_path, network_path);
    if (!controller_text.empty()) teleop::config::parse_controller(controller_text, sc.controller);
    if (duration > 0) sc.simulation.duration_s = duration;
    if (out_dir.empty()) {
      const std::string stem = std::filesystem::path(scenario_path).stem().string();
      out_dir = "out/sim/" + stem + "-" + teleop::config::to_string(sc.controller);
    }
    teleop::sim::SimOptions opt;
    opt.out_dir = out_dir;
    opt.stop = &g_stop;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    if (*seed_opt) opt.seed = seed;
    const bool tty = isatty(STDERR_FILENO) != 0;
    const auto start = std::chrono::steady_clock::now();
    auto last = start;
    if (!quiet) {
      // Progress only on runs longer than a second, at most twice a second.
      opt.progress = [&](double t, double total) {
        const auto now = std::chrono::steady_clock::now();
        if (now - start < std::chrono::seconds(1) || now - last < std::chrono::milliseconds(500)) {
          return;
        }
        last = now;
        std::fprintf(stderr, "%steleop-sim: t = %.1f / %.1f s (%.0f%%)%s", tty ? "\r" : "", t,
                     total, 100.0 * t / total, tty ? "" : "\n");
      };
    }
    const teleop::sim::SimResult r = teleop::sim::run(sc, opt);
    if (!quiet) {
      const teleop::metrics::Metrics& m = r.metrics;
      using teleop::metrics::figure_text;
      std::fprintf(stderr,
                   "%steleop-sim: %s %s, %.1f s simulated in %.3f s (%.0fx real time)%s\n"
                   "  bounded %s, rms_error_late %s (t >= %g s), max_error_late %s, "
                   "peak torque %.4g N m, torque TV %.4g N m/s\n"
                   "  wrote %s\n",
                   tty ? "\r" : "", sc.name.empty() ? scenario_path.c_str() : sc.name.c_str(),
                   teleop::config::to_string(sc.controller), m.duration_s, r.wall_s,
                   r.wall_s > 0 ? m.duration_s / r.wall_s : 0.0,
                   r.interrupted ? ", INTERRUPTED by a signal" : "", m.bounded ? "yes" : "NO",
                   figure_text(m.rms_error_late_rad, "%.4g rad").c_str(), m.late_from_s,
                   figure_text(m.max_error_late_rad, "%.4g rad").c_str(), m.peak_torque_nm,
                   m.torque_tv_rate_nm_per_s, out_dir.c_str());
    }
    // Interrupted, an empty late window is expected: the summary said why.
    if (!r.interrupted) {
      for (const std::string& w : teleop::metrics::empty_figure_warnings(r.metrics))
        std::fprintf(stderr, "teleop-sim: warning: %s\n", w.c_str());
    }
    if (r.interrupted) return 130;  // the summary said so; the outputs hold the steps run
    return r.metrics.bounded ? 0 : 1;
  } catch (const teleop::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "teleop-sim: " << e.what() << "\n";
    return 1;
  }
}

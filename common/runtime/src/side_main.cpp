// teleop-master / teleop-slave command line.
#include "teleop/runtime/side_main.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <iostream>

#include "teleop/runtime/side.hpp"
#include "teleop/core/time.hpp"
#include "teleop/core/validation.hpp"

namespace teleop::runtime {
namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<std::int64_t> g_signal_unix_ns{0};
// Async-signal-safe: lock-free atomics and clock_gettime only.
extern "C" void on_signal(int sig) {
  if (g_signal.load() == 0) {
    g_signal_unix_ns.store(realtime_ns());
    g_signal.store(sig);
  }
  g_stop.store(true);
}
}  // namespace

int side_main(int argc, char** argv, transport::Side side) {
  const std::string name = transport::to_string(side);
  const std::string other = side == transport::Side::kMaster ? "slave" : "master";
  CLI::App app{"teleop-" + name + ": the " + name +
               " side as its own process: the scenario's plant and controller at 1 kHz, state\n"
               "samples over Fast DDS (UDPv4) through the netem shim that imposes the incoming\n"
               "direction's delays, recording into --out. Start the " +
               other + " with the same scenario; either may start first."};
  std::string scenario_path, controller, out_dir, clock_mode = "assume_synchronized";
  SideOptions o;
  o.side = side;
  double offset_ms = 0.0;
  bool no_rt = false;
  double duration = 0.0;
  app.add_option("--scenario", scenario_path, "scenario file (Protobuf text format)")->required();
  app.add_option("--controller", controller, "aftc or ftc (default: the scenario's)")
      ->check(CLI::IsMember({"aftc", "ftc"}));
  std::string network_path;
  app.add_option("--network", network_path,
                 "replace the scenario's network block with FILE's: Protobuf text holding one\n"
                 "`network { ... }` block as in a scenario file (a relative trace_file is\n"
                 "resolved against FILE's directory). It is part of the scenario hash, so the " +
                     other + "\nmust be given the same block")
      ->type_name("FILE");
  app.add_option("--out", out_dir, "output directory (default out/" + name + ")");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--peer", o.peers,
                 "the " + other + "'s IPv4 address (repeatable; unicast discovery)");
  app.add_option("--interface", o.interfaces,
                 "local IPv4 address to use (repeatable; default all)");
  app.add_option("--clock-mode", clock_mode,
                 "assume_synchronized (same host, PTP, chrony) or estimate")
      ->check(CLI::IsMember({"assume_synchronized", "estimate"}));
  app.add_option("--inject-clock-offset-ms", offset_ms,
                 "shift this side's clock (testing the estimator)");
  app.add_option("--wait-timeout", o.wait_timeout_s, "seconds to wait for the " + other)
      ->check(CLI::PositiveNumber);
  app.add_option("--duration", duration, "override the scenario's duration [s]")
      ->check(CLI::PositiveNumber);
  app.add_flag("--no-realtime", no_rt, "do not try SCHED_FIFO and mlockall");
  std::string security_dir;
  app.add_option("--security-dir", security_dir,
                 "DDS-Security credentials (deploy/security/make-pki.sh); turns security on and "
                 "overrides the scenario's security.dir");
  app.add_flag("-q,--quiet", o.quiet, "no status line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (const auto& [option, list] : {std::pair{"--peer", &o.peers},
                                     std::pair{"--interface", &o.interfaces}}) {
    for (const std::string& ip : *list) {
      if (!is_ipv4_address(ip)) {
        std::cerr << "teleop-" << name << ": " << option << " " << ip
                  << ": expected an IPv4 address like 10.0.0.2\n";
        return 2;
      }
    }
  }
  // Fast DDS filters a whitelist down to the host's addresses, and with none left it waits for
  // the peer in vain: an address this host does not have is a usage error, said at once.
  if (!o.interfaces.empty()) {
    const std::vector<transport::LocalAddress> local = transport::local_ipv4_addresses();
    for (const std::string& ip : o.interfaces) {
      if (std::any_of(local.begin(), local.end(),
                      [&](const transport::LocalAddress& l) { return l.address == ip; }))
        continue;
      std::string have;
      for (const transport::LocalAddress& l : local)
        have += (have.empty() ? "" : ", ") + l.address + " (" + l.interface + ")";
      std::cerr << "teleop-" << name << ": --interface " << ip
                << ": this host has no such IPv4 address; it has "
                << (have.empty() ? std::string("none that could be listed") : have)
                << " (--interface takes this side's own address, --peer the " << other << "'s)\n";
      return 2;
    }
  }
  try {
    o.scenario = config::load_scenario(scenario_path, network_path);
    if (!controller.empty()) config::parse_controller(controller, o.scenario.controller);
    if (duration > 0) o.scenario.simulation.duration_s = duration;
  } catch (const ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  o.security.enabled = o.scenario.security.enabled || !security_dir.empty();
  o.security.dir = security_dir.empty() ? o.scenario.security.dir : security_dir;
  if (o.security.enabled) {
    try {
      transport::check_security_files(o.security, name);
    } catch (const std::runtime_error& e) {
      std::cerr << "teleop-" << name << ": " << e.what() << "\n";
      return 2;
    }
  }
  o.out_dir = out_dir.empty() ? "out/" + name : out_dir;
  o.clock_mode = clock_mode == "estimate" ? transport::ClockMode::kEstimate
                                          : transport::ClockMode::kAssumeSynchronized;
  o.inject_clock_offset_ns = static_cast<std::int64_t>(offset_ms * 1e6);
  o.try_realtime = !no_rt;
  o.stop = &g_stop;
  o.stop_signal = &g_signal;
  o.stop_unix_ns = &g_signal_unix_ns;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return run_side(o);
  } catch (const ConfigError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "teleop-" << name << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace teleop::runtime

// teleop-master / teleop-slave command line.
#include "teleop/cli/side_main.hpp"

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <string>

#include "teleop/cli/cli.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/runtime/side.hpp"

namespace teleop::cli {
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

// What the command line gives beyond runtime::SideOptions' own fields.
struct SideArgs {
  std::string prog;   // teleop-master or teleop-slave
  std::string name;   // master or slave
  std::string other;  // the peer's name
  ScenarioOptions scenario;
  std::string out_dir, clock_mode = "assume_synchronized", security_dir;
  double offset_ms = 0.0;
  bool no_rt = false;
  std::vector<std::string> console_peers;
};

void add_options(CLI::App& app, SideArgs& a, runtime::SideOptions& o) {
  add_scenario_options(app, a.scenario);
  add_network_option(
      app, a.scenario,
      "). It is part of the scenario hash, so the " + a.other + "\nmust be given the same block");
  app.add_option("--out", a.out_dir, "output directory (default out/" + a.name + ")");
  add_domain_option(app, o.domain, "DDS domain id");
  app.add_option("--peer", o.peers,
                 "the " + a.other + "'s IPv4 address (repeatable; unicast discovery)");
  add_interface_option(app, o.interfaces);
  if (a.name == "master") {
    app.add_option("--console-peer", a.console_peers,
                   "with the scenario's operator.console: the IPv4 address of the operator's "
                   "console host (repeatable; default 127.0.0.1: teleop-console or "
                   "teleop-monitor --drive on this host)");
  }
  app.add_option("--clock-mode", a.clock_mode,
                 "assume_synchronized (same host, PTP, chrony) or estimate")
      ->check(CLI::IsMember({"assume_synchronized", "estimate"}));
  app.add_option("--inject-clock-offset-ms", a.offset_ms,
                 "shift this side's clock (testing the estimator)");
  app.add_option("--wait-timeout", o.wait_timeout_s, "seconds to wait for the " + a.other)
      ->check(CLI::PositiveNumber);
  add_duration_option(app, a.scenario);
  app.add_flag("--no-realtime", a.no_rt, "do not try SCHED_FIFO and mlockall");
  app.add_option("--security-dir", a.security_dir,
                 "DDS-Security credentials (deploy/security/make-pki.sh); turns security on and "
                 "overrides the scenario's security.dir");
  app.add_flag("-q,--quiet", o.quiet, "no status line");
}

// Fast DDS filters a whitelist down to the host's addresses, and with none left it waits for
// the peer in vain: an address this host does not have is a usage error, said at once.
bool check_interfaces_are_local(const SideArgs& a, const std::vector<std::string>& interfaces) {
  if (interfaces.empty()) return true;
  const std::vector<transport::LocalAddress> local = transport::local_ipv4_addresses();
  for (const std::string& ip : interfaces) {
    if (std::any_of(local.begin(), local.end(),
                    [&](const transport::LocalAddress& l) { return l.address == ip; }))
      continue;
    std::string have;
    for (const transport::LocalAddress& l : local)
      have += (have.empty() ? "" : ", ") + l.address + " (" + l.interface + ")";
    log::error(a.prog.c_str(),
               "--interface %s: this host has no such IPv4 address; it has %s (--interface takes "
               "this side's own address, --peer the %s's)",
               ip.c_str(), have.empty() ? "none that could be listed" : have.c_str(),
               a.other.c_str());
    return false;
  }
  return true;
}

// Security on when the scenario or --security-dir says so; its files checked before DDS starts.
bool set_security(const SideArgs& a, runtime::SideOptions& o) {
  o.security.enabled = o.scenario.security.enabled || !a.security_dir.empty();
  o.security.dir = a.security_dir.empty() ? o.scenario.security.dir : a.security_dir;
  if (!o.security.enabled) return true;
  try {
    transport::check_security_files(o.security, a.name);
  } catch (const std::runtime_error& e) {
    log::error(a.prog.c_str(), "%s", e.what());
    return false;
  }
  return true;
}

// The remaining fields of `o` from the command line, and the stop signals wired to it.
void finish_options(const SideArgs& a, runtime::SideOptions& o) {
  o.out_dir = a.out_dir.empty() ? "out/" + a.name : a.out_dir;
  o.clock_mode = a.clock_mode == "estimate" ? transport::ClockMode::kEstimate
                                            : transport::ClockMode::kAssumeSynchronized;
  o.inject_clock_offset_ns = static_cast<std::int64_t>(a.offset_ms * 1e6);
  o.try_realtime = !a.no_rt;
  if (!a.console_peers.empty()) o.console_peers = a.console_peers;
  o.stop = &g_stop;
  o.stop_signal = &g_signal;
  o.stop_unix_ns = &g_signal_unix_ns;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

}  // namespace

int side_main(int argc, char** argv, transport::Side side) {
  SideArgs a;
  a.name = transport::to_string(side);
  a.prog = "teleop-" + a.name;
  a.other = side == transport::Side::kMaster ? "slave" : "master";
  CLI::App app{a.prog + ": the " + a.name +
               " side as its own process: the scenario's plant and controller at 1 kHz, state\n"
               "samples over Fast DDS (UDPv4) through the netem shim that imposes the incoming\n"
               "direction's delays, recording into --out. Start the " +
               a.other + " with the same scenario; either may start first."};
  runtime::SideOptions o;
  o.side = side;
  add_options(app, a, o);
  if (const std::optional<int> code = parse(app, argc, argv)) return *code;
  if (!check_ipv4_list(a.prog.c_str(), "--peer", o.peers) ||
      !check_ipv4_list(a.prog.c_str(), "--interface", o.interfaces) ||
      !check_ipv4_list(a.prog.c_str(), "--console-peer", a.console_peers) ||
      !check_interfaces_are_local(a, o.interfaces)) {
    return 2;
  }
  try {
    o.scenario = load_scenario(a.scenario, a.prog.c_str());
  } catch (const ConfigError& e) {
    log::plain("%s", e.what());
    return 2;
  }
  if (!set_security(a, o)) return 2;
  finish_options(a, o);
  return run(a.prog.c_str(), [&] { return runtime::run_side(o); });
}

}  // namespace teleop::cli

// One side as a process: DDS endpoint with the shim, the 1 kHz control thread, publisher,
// recorder and status (docs/design.md#processes-and-threads). teleop-master and teleop-slave are
// this plus a command line.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/transport/endpoint.hpp"
#include "teleop/transport/security.hpp"

namespace teleop::runtime {

struct SideOptions {
  transport::Side side = transport::Side::kMaster;
  config::Scenario scenario;  ///< loaded and validated; controller override applied
  std::string out_dir;        ///< recording.mcap, metrics.json, side.json, packets_in.csv
  int domain = 0;
  std::vector<std::string> peers;       ///< the other side's IPv4 address(es)
  std::vector<std::string> interfaces;  ///< local IPv4 address(es) to use
  transport::ClockMode clock_mode = transport::ClockMode::kAssumeSynchronized;
  std::int64_t inject_clock_offset_ns = 0;
  double wait_timeout_s = 60.0;  ///< for the other side to appear
  double start_delay_s = 1.0;    ///< the master schedules the common start this far ahead
  bool quiet = false;
  bool try_realtime = true;                 ///< SCHED_FIFO and mlockall (a failure is a warning)
  transport::SecurityOptions security;      ///< DDS-Security (scenario `security`, --security-dir)
  /// Master with a console (scenario operator.console): where consoles are discovered
  /// (--console-peer; the operator's host, this host by default).
  std::vector<std::string> console_peers{"127.0.0.1"};
  const std::atomic<bool>* stop = nullptr;  ///< set by SIGINT/SIGTERM
  const std::atomic<int>* stop_signal = nullptr;            ///< which one (side.json)
  const std::atomic<std::int64_t>* stop_unix_ns = nullptr;  ///< when (CLOCK_REALTIME)
};

/// Runs the side to the end of the scenario (or until *stop). Returns the exit code: 0 done,
/// 1 runtime failure (DDS, peer never came, output not writable), 2 refused configuration
/// (the peer's digest does not match), 130 interrupted.
int run_side(const SideOptions& options);

}  // namespace teleop::runtime

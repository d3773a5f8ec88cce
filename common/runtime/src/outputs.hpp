// What one side writes beside its recording at the end of a run (docs/design.md#outputs):
// packets_in.csv (the incoming packets' fates, replayable in teleop-sim packet mode), metrics.json
// (this side's figures) and side.json (counters, the safety layer, the peer's departure, clock,
// shim, resources).
#pragma once

#include <cstdint>
#include <string>

#include "recorder.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/runtime/side.hpp"
#include "teleop/transport/console.hpp"
#include "teleop/transport/endpoint.hpp"

namespace teleop::runtime {

/// The incoming state packets' fates (delivered, dropped).
struct PacketCounts {
  std::uint64_t delivered = 0, dropped = 0;
  double loss() const noexcept {
    return delivered + dropped
               ? static_cast<double>(dropped) / static_cast<double>(delivered + dropped)
               : 0.0;
  }
};

/// Writes `dir`/packets_in.csv in the netem trace format from the shim's ground truth: the state
/// writer's datagrams (RTPS sequence number n carries step n - 1, sent at t = (n - 1) h).
PacketCounts write_packets_in(const std::string& dir, const RunSeries& fig, double step_s);

/// Everything side.json reports.
struct SideReport {
  const SideOptions* options = nullptr;
  std::int64_t steps_run = 0, first_step = 0;
  std::uint64_t deadline_misses = 0, log_dropped = 0, controller_seq_violations = 0;
  std::uint64_t unpublished = 0;  ///< non-finite samples the tick did not publish
  const RunSeries* figures = nullptr;
  PacketCounts packets;
  control::SafetyParams safety;
  std::string watchdog_age_source;  ///< config::watchdog_age_source()
  std::string recording_error;      ///< metrics::RunOutputs::recording_error(); empty: none
  control::SafetyCounters safety_counters;
  double step_s = 0.001;
  transport::EndpointCounters endpoint;
  bool have_console = false;          ///< the master read a console (scenario operator.console)
  transport::ConsoleCounters console;  ///< its reader's counters
  transport::ClockSyncEstimate clock;
  netem::ShimStats shim;
  transport::PeerGoneNotice peer_gone;
  std::int64_t start_mono_ns = 0, end_mono_ns = 0;
  const HoldTimes* holds = nullptr;  ///< when the first holds began and ended
  RealtimeSetup realtime;
  long rss_start_kb = 0;
};

/// The peer's departure as this side saw it, and the safe hold that followed.
struct PeerGoneSummary {
  bool gone = false;                  ///< the peer went while this side's loop ran
  const char* reason = "";            ///< transport::to_string(PeerGone)
  double t_s = 0.0;                   ///< when this side learnt it [s since the common start]
  bool held = false;                  ///< a safe hold followed (or was under way)
  double hold_after_notice_ms = NAN;  ///< from the notice to that hold (0: already holding)
  double held_s = NAN;                ///< how long that hold lasted
  bool held_to_end = false;  ///< it lasted to the end of this side's run (the peer never came back)
};
PeerGoneSummary peer_gone_summary(const SideReport& r);

/// "fault at t = 0.004 s: ..." when the supervisor refused a torque or the side's state, "" when
/// it did not: for the run's last line.
std::string fault_text(const SideReport& r);

/// side.json text.
std::string side_json(const SideReport& r);

/// Resident memory of this process [kB].
long resident_kb();

}  // namespace teleop::runtime

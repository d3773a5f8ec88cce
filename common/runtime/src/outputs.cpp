// The end-of-run outputs of one side (see outputs.hpp).
#include "outputs.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "teleop/core/json_writer.hpp"
#include "teleop/core/quantile.hpp"

namespace teleop::runtime {
namespace {

namespace fs = std::filesystem;
using json::Object;

double tv_s(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

Object p50_p99(const std::vector<double>& v, bool with_max) {
  Object o;
  o.num("p50", quantile(v, 0.5)).num("p99", quantile(v, 0.99));
  if (with_max) o.num("max", quantile(v, 1.0));
  return o;
}

// When this side first saw the peer go, how long after that its safe hold began and how long it
// lasted; null when the peer never went while the loop ran.
std::string peer_gone_json(const SideReport& r) {
  const PeerGoneSummary g = peer_gone_summary(r);
  if (!g.gone) return "null";
  return Object()
      .str("reason", g.reason)
      .num("t_s", g.t_s)
      .integer("unix_ns", r.peer_gone.unix_ns)
      .num("hold_after_notice_ms", g.hold_after_notice_ms)
      .num("held_s", g.held_s)
      .boolean("held_to_end", g.held_to_end)
      .text();
}

// What the control thread's own real-time set-up gave: null when it was not tried.
std::string realtime_json(const RealtimeSetup& rt) {
  if (!rt.tried) return "null";
  return Object()
      .boolean("sched_fifo", rt.fifo_error == 0)
      .boolean("memory_locked", rt.mlock_error == 0)
      .text();
}

// Which signal stopped this side, and when (CLOCK_REALTIME); null when it ran to the end.
std::string stopped_json(const SideOptions& o) {
  const int sig = o.stop_signal ? o.stop_signal->load() : 0;
  if (!o.stop->load() || sig == 0) return "null";
  return Object()
      .str("signal", sig == SIGINT    ? "SIGINT"
                     : sig == SIGTERM ? "SIGTERM"
                                      : "other")
      .integer("unix_ns", o.stop_unix_ns ? o.stop_unix_ns->load() : 0)
      .text();
}

// The first refused torque or state (docs/safety.md), when and why; null when none was.
std::string fault_json(const SideReport& r) {
  const control::SafetyCounters& c = r.safety_counters;
  if (c.fault == control::Fault::kNone) return "null";
  return Object()
      .str("reason", control::to_string(c.fault))
      .num("t_s", static_cast<double>(r.first_step + c.fault_step) * r.step_s)
      .uinteger("steps", c.fault_steps)
      .uinteger("samples_not_published", r.unpublished)
      .text();
}

}  // namespace

std::string fault_text(const SideReport& r) {
  const control::SafetyCounters& c = r.safety_counters;
  if (c.fault == control::Fault::kNone) return "";
  char b[200];
  std::snprintf(b, sizeof b,
                "fault at t = %.3f s: %s; safe hold from then on (%llu steps), %llu samples not "
                "published",
                static_cast<double>(r.first_step + c.fault_step) * r.step_s,
                control::to_string(c.fault), static_cast<unsigned long long>(c.fault_steps),
                static_cast<unsigned long long>(r.unpublished));
  return b;
}

PeerGoneSummary peer_gone_summary(const SideReport& r) {
  const transport::PeerGoneNotice& g = r.peer_gone;
  PeerGoneSummary out;
  // A peer that leaves after this side's loop ended (the normal end of a run) is not news.
  if (g.reason == transport::PeerGone::kNone || g.mono_ns > r.end_mono_ns) return out;
  out.gone = true;
  out.reason = transport::to_string(g.reason);
  out.t_s = static_cast<double>(g.mono_ns - r.start_mono_ns) * 1e-9;
  // The hold under way at the notice (the age watchdog may come first), else the first after it.
  const HoldTimes& h = *r.holds;
  for (std::size_t i = 0; i < h.seen; ++i) {
    const bool ended = i < h.ended_count;
    const std::int64_t end = ended ? h.ended[i] : r.end_mono_ns;
    if (end < g.mono_ns) continue;
    out.held = true;
    out.hold_after_notice_ms =
        std::max<double>(0.0, static_cast<double>(h.began[i] - g.mono_ns) * 1e-6);
    out.held_s = static_cast<double>(end - h.began[i]) * 1e-9;
    out.held_to_end = !ended;
    break;
  }
  return out;
}

long resident_kb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

PacketCounts write_packets_in(const std::string& dir, const RunSeries& fig, double h) {
  // The state writer's datagrams: the writer with the most of them (the session topic has a few).
  std::map<std::uint32_t, std::size_t> per_writer;
  for (const netem::GroundTruth& g : fig.truth) ++per_writer[g.writer_entity];
  std::uint32_t state_writer = 0;
  std::size_t most = 0;
  for (const auto& [entity, count] : per_writer) {
    if (count > most) {
      most = count;
      state_writer = entity;
    }
  }
  std::vector<netem::TraceRow> trace;
  PacketCounts n;
  for (const netem::GroundTruth& g : fig.truth) {
    if (g.duplicate || g.writer_entity != state_writer || g.writer_sn == 0) continue;
    const bool drop = g.drop != netem::DropReason::kNone;
    (drop ? n.dropped : n.delivered)++;
    trace.push_back({static_cast<double>(g.writer_sn - 1) * h,
                     drop ? 0.0 : static_cast<double>(g.due_ns - g.arrival_ns) * 1e-9, drop});
  }
  std::sort(trace.begin(), trace.end(), [](const netem::TraceRow& a, const netem::TraceRow& b) {
    return a.t_send_s < b.t_send_s;
  });
  if (!trace.empty()) netem::save_trace((fs::path(dir) / "packets_in.csv").string(), trace);
  return n;
}

std::string side_json(const SideReport& r) {
  const SideOptions& o = *r.options;
  const RunSeries& f = *r.figures;
  const transport::EndpointCounters& c = r.endpoint;
  const control::SafetyCounters& sf = r.safety_counters;
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  Object rejected;
  for (int k = 1; k < transport::kRejectKinds; ++k)
    rejected.uinteger(transport::to_string(static_cast<transport::Reject>(k)),
                      c.rejected[static_cast<std::size_t>(k)]);
  Object side(/*multiline=*/true);
  side.str("side", to_string(o.side))
      .integer("steps", r.steps_run)
      .uinteger("deadline_misses", r.deadline_misses)
      .num("deadline_miss_ratio",
           static_cast<double>(r.deadline_misses) / static_cast<double>(r.steps_run))
      .object("loop_lateness_us", p50_p99(f.lateness_us, true))
      .object("delay_in_ms", p50_p99(f.true_ms, true))
      .object("delay_est_ms", p50_p99(f.est_ms, false))
      .object("delay_est_error_ms", p50_p99(f.est_err_ms, false))
      .num("loss_in", r.packets.loss())
      .uinteger("samples_received", c.received)
      .integer("first_step", r.first_step)
      .uinteger("controller_seq_violations", r.controller_seq_violations)
      .object("safety", Object()
                            .num("watchdog_age_s", r.safety.watchdog_age_s)
                            .str("watchdog_age_source", r.watchdog_age_source)
                            .uinteger("hold_entries", sf.hold_entries)
                            .num("hold_s", static_cast<double>(sf.hold_steps) * r.step_s)
                            .uinteger("resumes", sf.resumes)
                            .uinteger("torque_limit_steps", sf.torque_limit_steps)
                            .uinteger("velocity_limit_steps", sf.velocity_limit_steps)
                            .uinteger("position_limit_steps", sf.position_limit_steps)
                            .uinteger("dds_deadline_missed", c.deadline_missed)
                            .uinteger("dds_liveliness_lost", c.liveliness_lost))
      .raw("fault", fault_json(r))
      .raw("recording_error",
           r.recording_error.empty() ? "null" : Object().str("what", r.recording_error).text())
      .raw("peer_gone", peer_gone_json(r))
      .raw("stopped", stopped_json(o))
      .uinteger("foreign_sessions", c.foreign_sessions)
      .uinteger("peer_adoptions", c.peer_adoptions)
      .uinteger("samples_rejected", c.rejected_total())
      .object("rejected", rejected)
      .raw("console", r.have_console ? Object()
                                           .uinteger("received", r.console.received)
                                           .uinteger("accepted", r.console.accepted)
                                           .uinteger("foreign", r.console.foreign)
                                           .uinteger("invalid", r.console.invalid)
                                           .uinteger("foreign_stops", r.console.foreign_stops)
                                           .uinteger("pins", r.console.pins)
                                           .integer("writers", r.console.writers)
                                           .boolean("pinned", r.console.pinned)
                                           .text()
                                     : "null")
      .str("clock_mode",
           o.clock_mode == transport::ClockMode::kEstimate ? "estimate" : "assume_synchronized")
      .num("clock_offset_est_ms", static_cast<double>(r.clock.offset_ns) * 1e-6)
      .num("clock_offset_bound_ms", static_cast<double>(r.clock.asymmetry_bound_ns) * 1e-6)
      .num("clock_round_trip_ms", static_cast<double>(r.clock.round_trip_ns) * 1e-6)
      .num("injected_clock_offset_ms", static_cast<double>(o.inject_clock_offset_ns) * 1e-6)
      .object("shim", Object()
                          .uinteger("datagrams", r.shim.user_datagrams)
                          .uinteger("dropped", r.shim.dropped)
                          .uinteger("duplicated", r.shim.duplicated)
                          .uinteger("released_late", r.shim.released_late)
                          .uinteger("queue_high_water", r.shim.queue_high_water))
      .num("cpu_user_s", tv_s(ru.ru_utime))
      .num("cpu_system_s", tv_s(ru.ru_stime))
      .object("resident_kb", Object()
                                 .integer("start", r.rss_start_kb)
                                 .integer("end", resident_kb())
                                 .integer("max", ru.ru_maxrss))
      .uinteger("log_dropped", r.log_dropped)
      .raw("realtime", realtime_json(r.realtime));
  return side.text();
}

}  // namespace teleop::runtime

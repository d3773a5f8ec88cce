// One side as a process (docs/design.md#processes-and-threads): the session (session.cpp), then
// four threads: control (the only real-time one, side_tick.hpp), publisher, recorder
// (recorder.hpp), and the status line on this one; then the outputs (outputs.cpp).
#include "teleop/runtime/side.hpp"

#include <pthread.h>
#include <semaphore.h>
#include <sys/prctl.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "outputs.hpp"
#include "recorder.hpp"
#include "session.hpp"
#include "teleop/core/log.hpp"
#include "teleop/core/time.hpp"
#include "teleop/metrics/header.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/rt_floor.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/runtime/side_tick.hpp"

namespace teleop::runtime {
namespace {

namespace fs = std::filesystem;

// The status line, 2 Hz on stderr, until the control loop ends; says once that the peer left.
void status_loop(const SideOptions& o, transport::Endpoint& ep, const LiveStatus& live,
                 const std::atomic<bool>& done, std::int64_t start_mono) {
  const char* name = to_string(o.side);
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  bool told_gone = false;
  const char* est_name = o.side == Side::kMaster ? "delay_est_bwd" : "delay_est_fwd";
  while (!done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (o.quiet || mono_ns() < start_mono) continue;
    // A peer that leaves once the run's last step is due ends the run as planned: not news.
    const std::int64_t run_end =
        start_mono + std::llround(sc.simulation.duration_s / h) * std::llround(h * 1e9);
    if (const transport::PeerGoneNotice g = ep.first_peer_gone();
        !told_gone && g.reason != transport::PeerGone::kNone && g.mono_ns < run_end &&
        !done.load()) {
      told_gone = true;
      log::info(name, "the %s left at t = %.3f s (%s); holding until it rejoins",
                to_string(other(o.side)), static_cast<double>(g.mono_ns - start_mono) * 1e-9,
                transport::to_string(g.reason));
    }
    const transport::EndpointCounters c = ep.counters();
    const transport::ClockSyncEstimate ce = ep.clock_estimate();
    const netem::ShimStats ss = ep.shim().stats();
    // Before the first remote sample there is no estimate (not a delay of 0).
    char delay[32] = "no sample yet";
    if (live.have_remote.load())
      std::snprintf(delay, sizeof delay, "%6.1f ms", live.delay_est_ms.load());
    // No "prog: " prefix: the line starts with the side's name and then t=.
    log::plain(
        "%s t=%6.1f/%.0f s |e|max %.4f rad  %s %s  offset %+7.2f ms  rx %llu  "
        "rejected %llu  shim drop %llu  misses %llu  holds %llu  limits %llu%s%s",
        name, static_cast<double>(live.k.load()) * h, sc.simulation.duration_s, live.max_e.load(),
        est_name, delay, static_cast<double>(ce.offset_ns) * 1e-6,
        static_cast<unsigned long long>(c.accepted),
        static_cast<unsigned long long>(c.rejected_total()),
        static_cast<unsigned long long>(ss.dropped),
        static_cast<unsigned long long>(live.misses.load()),
        static_cast<unsigned long long>(live.holds.load()),
        static_cast<unsigned long long>(live.limit_steps.load()),
        live.mode.load() == 0   ? ""
        : live.mode.load() == 1 ? "  SAFE HOLD"
                                : "  resuming",
        ep.peer_alive() ? "" : "  (peer gone)");
  }
}

// The run's last line on stderr: how it ended (done, or interrupted at t by the signal), the
// figures that have data, and the peer's departure with the hold that followed; warnings (a late
// window without steps) on the lines before it.
std::string last_line(const SideReport& r, const metrics::Metrics& m, std::int64_t last_k) {
  const SideOptions& o = *r.options;
  const char* name = to_string(o.side);
  const bool interrupted = o.stop->load();
  char head[160];
  if (interrupted) {
    const int sig = o.stop_signal ? o.stop_signal->load() : 0;
    std::snprintf(head, sizeof head, "%s: interrupted at t = %.1f s by %s", name,
                  static_cast<double>(last_k) * r.step_s,
                  sig == SIGINT    ? "SIGINT"
                  : sig == SIGTERM ? "SIGTERM"
                                   : "a stop request");
  } else {
    std::snprintf(head, sizeof head, "%s: done", name);
  }
  std::string line;
  // Stopped early, the late window is empty as a matter of course: no figure, no warning.
  if (!interrupted) {
    for (const std::string& w : metrics::empty_figure_warnings(m))
      line += std::string(name) + ": warning: " + w + "\n";
  }
  char body[256];
  std::snprintf(body, sizeof body, ", %lld steps, %llu deadline misses",
                static_cast<long long>(r.steps_run),
                static_cast<unsigned long long>(r.deadline_misses));
  line += head;
  line += body;
  if (!metrics::late_window_empty(m) || !interrupted)
    line += ", rms_error_late " + metrics::figure_text(m.rms_error_late_rad, "%.4f rad") +
            " (this side)";
  std::snprintf(body, sizeof body, ", rejected %llu; wrote %s",
                static_cast<unsigned long long>(r.endpoint.rejected_total()), o.out_dir.c_str());
  line += body;
  const PeerGoneSummary g = peer_gone_summary(r);
  if (g.gone) {
    std::snprintf(body, sizeof body, "; the %s went at t = %.1f s (%s)", to_string(other(o.side)),
                  g.t_s, g.reason);
    line += body;
    if (g.held) {
      std::snprintf(body, sizeof body, " and this side held for %.1f s%s", g.held_s,
                    g.held_to_end ? ", to the end of its run" : " until it came back");
      line += body;
    } else {
      line += r.safety.enabled ? "; no safe hold followed"
                               : "; no safe hold followed (the scenario's safety is off)";
    }
  }
  // The supervisor refused the torque or this side's state: the run's summary says so last.
  if (const std::string f = fault_text(r); !f.empty()) line += "; " + f;
  if (!r.recording_error.empty()) line += "; the recording is incomplete: " + r.recording_error;
  return line;
}

// The publisher thread's work: DDS writes take locks, so they happen here, woken per sample.
// Stopped by a signal, it ends with a last sample that says so and removes the writer: the peer
// holds at once instead of driving on the ageing sample until its watchdog.
void publish_until_done(const SideOptions& o, transport::Endpoint& ep,
                        SpscRing<transport::StateSample>& pub_q, sem_t& pub_sem,
                        const std::atomic<bool>& done) {
  transport::StateSample s;
  bool any = false;
  while (true) {
    sem_wait(&pub_sem);
    const bool finished = done.load();
    while (pub_q.pop(&s, 1) == 1) {
      ep.publish(s);
      any = true;
    }
    if (finished) {
      if (o.stop->load() && any) ep.announce_shutdown(s);
      return;
    }
  }
}

void warn_realtime(const char* name, const RealtimeSetup& rt, bool quiet) {
  if (quiet || !rt.tried) return;
  if (rt.fifo_error != 0)
    log::warn(name, "SCHED_FIFO not available (%s); running SCHED_OTHER",
              std::strerror(rt.fifo_error));
  if (rt.mlock_error != 0) log::warn(name, "mlockall failed (%s)", std::strerror(rt.mlock_error));
}

// The recording of this side's half of the run.
recording::HeaderInfo side_header(const SideOptions& o, const SessionPlan& plan) {
  const config::Scenario& sc = o.scenario;
  const config::DirectionConfig& in_dir =
      o.side == Side::kMaster ? sc.network.backward : sc.network.forward;
  recording::HeaderInfo h =
      metrics::recording_header(sc, std::string("teleop-") + to_string(o.side));
  h.seed = in_dir.link.seed;
  h.start_unix_ns = plan.start_rt;
  h.has_master = o.side == Side::kMaster;
  h.has_slave = o.side == Side::kSlave;
  return h;
}

// The queues between the threads and what the run keeps for its outputs, committed up front so
// that resident memory stays flat while it runs.
template <int N>
struct RunState {
  RunState(const SideOptions& o, transport::Endpoint& ep, const SessionPlan& plan,
           std::int64_t steps)
      : outputs(o.out_dir, side_header(o, plan), {/*recording=*/true, /*trajectory=*/false}),
        recorder(o.side, ep.shim(), log_q, outputs, series, o.scenario.simulation.step_s) {
    sem_init(&pub_sem, 0, 0);
    const std::size_t n_steps = static_cast<std::size_t>(steps - plan.k_first) + 16;
    series.commit(n_steps);
    outputs.commit(n_steps);
    rss_start_kb = resident_kb();
  }
  ~RunState() { sem_destroy(&pub_sem); }

  SpscRing<transport::StateSample> pub_q{1024};
  SpscRing<TickRecord> log_q{16384};
  sem_t pub_sem;
  std::atomic<bool> done{false};
  RunSeries series;
  metrics::RunOutputs outputs;
  Recorder<N> recorder;
  long rss_start_kb = 0;
  RealtimeSetup realtime;
  std::int64_t end_mono = 0;
};

// The four threads, from the common start to the end of the run.
template <int N>
void run_threads(const SideOptions& o, transport::Endpoint& ep, const SessionPlan& plan,
                 std::int64_t steps, SideTick<N>& tick, RunState<N>& st) {
  const TickQueues io{&ep.inbox(), &st.pub_q, &st.pub_sem, &st.log_q};
  const std::int64_t period_ns = std::llround(o.scenario.simulation.step_s * 1e9);
  // Control: the only real-time thread; it makes itself real-time before its first tick. No
  // allocation, lock, log or throw inside the loop.
  std::thread control([&] {
    prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
    pthread_setname_np(pthread_self(), "control");
    if (o.try_realtime) st.realtime = make_realtime();
    run_control_loop(
        tick, io, plan.start_mono, period_ns, plan.k_first, steps,
        [&ep]() noexcept { return ep.peer_lost(); }, *o.stop, st.done);
    st.end_mono = mono_ns();
  });
  std::thread publisher([&] {
    pthread_setname_np(pthread_self(), "publisher");
    publish_until_done(o, ep, st.pub_q, st.pub_sem, st.done);
  });
  std::thread recorder([&] {
    pthread_setname_np(pthread_self(), "recorder");
    st.recorder.run(st.done);
  });
  status_loop(o, ep, st.recorder.live(), st.done, plan.start_mono);
  control.join();
  publisher.join();
  recorder.join();
}

template <int N>
SideReport side_report(const SideOptions& o, transport::Endpoint& ep, const SessionPlan& plan,
                       const SideTick<N>& tick, const RunState<N>& st, PacketCounts packets) {
  SideReport r;
  r.options = &o;
  r.steps_run = tick.last().k + 1 - plan.k_first;
  r.first_step = plan.k_first;
  r.deadline_misses = tick.misses();
  r.log_dropped = tick.log_dropped();
  r.unpublished = tick.unpublished();
  r.controller_seq_violations = tick.seq_violations();
  r.figures = &st.series;
  r.packets = packets;
  r.safety = config::safety_for(o.scenario, o.side);
  r.watchdog_age_source = config::watchdog_age_source(o.scenario, o.side);
  r.safety_counters = tick.supervisor().counters();
  r.step_s = o.scenario.simulation.step_s;
  r.endpoint = ep.counters();
  r.clock = ep.clock_estimate();
  r.shim = ep.shim().stats();
  r.peer_gone = ep.first_peer_gone();
  r.start_mono_ns = plan.start_mono;
  r.end_mono_ns = st.end_mono;
  r.holds = &st.recorder.holds();
  r.realtime = st.realtime;
  r.rss_start_kb = st.rss_start_kb;
  return r;
}

template <int N>
int run_side_process(const SideOptions& o) {
  const char* name = to_string(o.side);
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  const std::int64_t steps = std::llround(sc.simulation.duration_s / h);
  SideTick<N> tick;
  tick.configure(sc, o.side);  // a refused configuration ends here, before any DDS traffic
  fs::create_directories(o.out_dir);

  transport::SessionDigest mine = session_digest(o, N);
  if (!o.quiet && o.security.enabled)
    log::info(name, "DDS-Security on (credentials in %s)", o.security.dir.c_str());
  transport::Endpoint ep(endpoint_options(o, N), mine);
  // The operator's console: a participant of its own, without the shim (the input does not
  // cross the link), created before the handshake so that a console can connect early.
  std::unique_ptr<transport::ConsoleReader> console;
  if (o.side == Side::kMaster && sc.op.console.enabled) {
    transport::ConsoleOptions co;
    co.domain = o.domain;
    co.peers = o.console_peers;
    co.security = o.security;
    console = std::make_unique<transport::ConsoleReader>(co, static_cast<std::uint32_t>(N));
    if (!o.quiet)
      log::info(name, "reading the operator's console on topic %s", transport::kOperatorTopic);
  }
  const SessionPlan plan = establish_session(ep, mine, o);
  if (plan.exit_code != 0) return plan.exit_code;

  RunState<N> st(o, ep, plan, steps);
  TickQueues io{&ep.inbox(), &st.pub_q, &st.pub_sem, &st.log_q};
  if (console) io.console = &console->inbox();
  tick.attach(io);
  run_threads(o, ep, plan, steps, tick, st);
  warn_realtime(name, st.realtime, o.quiet);

  // Outputs beside the recording.
  const PacketCounts packets = write_packets_in(o.out_dir, st.series, h);
  const metrics::Metrics m = st.outputs.finish();
  SideReport report = side_report(o, ep, plan, tick, st, packets);
  if (console) {
    report.have_console = true;
    report.console = console->counters();
  }
  report.recording_error = st.outputs.recording_error();
  std::ofstream((fs::path(o.out_dir) / "side.json").string()) << side_json(report);
  // Printed with --quiet too: it is a warning, not the status line. Before the last line, which
  // says how the run ended and is what a reader (and the tests) take as the run's summary.
  const std::string late = metrics::deadline_warning(
      report.steps_run > 0
          ? static_cast<double>(report.deadline_misses) / static_cast<double>(report.steps_run)
          : NAN,
      metrics::rt_floor());
  if (!late.empty()) log::warn(name, "%s", late.c_str());
  if (!o.quiet) log::plain("%s", last_line(report, m, tick.last().k).c_str());
  if (o.stop->load()) return 130;
  return report.safety_counters.fault != control::Fault::kNone ? 1 : 0;
}

}  // namespace

int run_side(const SideOptions& o) {
  if (o.scenario.dof == 2) return run_side_process<2>(o);
  return run_side_process<3>(o);
}

}  // namespace teleop::runtime

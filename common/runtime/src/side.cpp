// One side as a process (DESIGN.md section 5): the session (session.cpp), then four threads:
// control (the only real-time one, control_tick.hpp), publisher, recorder (recorder.hpp), and the
// status line on this one; then the outputs (outputs.cpp).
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
#include "realtime.hpp"
#include "recorder.hpp"
#include "session.hpp"
#include "teleop/core/time.hpp"
#include "teleop/metrics/header.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/rt_floor.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/runtime/control_tick.hpp"

namespace teleop::runtime {
namespace {

namespace fs = std::filesystem;

// The status line, 2 Hz on stderr, until the control loop ends; says once that the peer left.
void status_loop(const SideOptions& o, transport::Endpoint& ep, const Live& live,
                 std::int64_t start_mono) {
  const char* name = to_string(o.side);
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  bool told_gone = false;
  while (!live.done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (o.quiet || mono_ns() < start_mono) continue;
    // A peer that leaves once the run's last step is due ends the run as planned: not news.
    const std::int64_t run_end =
        start_mono + std::llround(sc.simulation.duration_s / h) * std::llround(h * 1e9);
    if (const transport::PeerGoneNotice g = ep.first_peer_gone();
        !told_gone && g.reason != transport::PeerGone::kNone && g.mono_ns < run_end &&
        !live.done.load()) {
      told_gone = true;
      std::fprintf(stderr, "%s: the %s left at t = %.3f s (%s); holding until it rejoins\n", name,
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
    std::fprintf(stderr,
                 "%s t=%6.1f/%.0f s |e|max %.4f rad  dT_est %s  offset %+7.2f ms  rx %llu  "
                 "rejected %llu  shim drop %llu  misses %llu  holds %llu  limits %llu%s%s\n",
                 name, static_cast<double>(live.k.load()) * h, sc.simulation.duration_s,
                 live.max_e.load(), delay, static_cast<double>(ce.offset_ns) * 1e-6,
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
                  sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a stop request");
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
  return line;
}

template <int N>
int run_dof(const SideOptions& o) {
  const char* name = to_string(o.side);
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  const std::int64_t steps = std::llround(sc.simulation.duration_s / h);
  const std::int64_t period_ns = std::llround(h * 1e9);

  SideLoop<N> loop;
  loop.configure(sc, o.side);
  fs::create_directories(o.out_dir);

  transport::SessionDigest mine = session_digest(o, N);
  if (!o.quiet && o.security.enabled)
    std::fprintf(stderr, "%s: DDS-Security on (credentials in %s)\n", name, o.security.dir.c_str());
  transport::Endpoint ep(endpoint_options(o, N), mine);
  const SessionPlan plan = establish_session(ep, mine, o);
  if (plan.exit_code != 0) return plan.exit_code;

  const config::DirectionConfig& in_dir =
      o.side == Side::kMaster ? sc.network.backward : sc.network.forward;
  recording::HeaderInfo header = metrics::recording_header(sc, std::string("teleop-") + name);
  header.seed = in_dir.link.seed;
  header.start_unix_ns = plan.start_rt;
  recording::Writer writer((fs::path(o.out_dir) / "recording.pb").string(), header);

  SpscRing<transport::StateSample> pub_q(1024);
  SpscRing<StepLog> log_q(16384);
  sem_t pub_sem;
  sem_init(&pub_sem, 0, 0);
  Live live;
  const TickIo io{&ep.inbox(), &pub_q, &pub_sem, &log_q, &live};
  ControlTick<N> tick(loop, io);

  // Every figure kept for the end of the run is committed now (resident memory stays flat).
  const std::size_t n_steps = static_cast<std::size_t>(steps - plan.k_first) + 16;
  RunFigures figures;
  figures.commit(n_steps);
  const long rss_start_kb = resident_kb();
  metrics::MetricsAccumulator metrics(
      mine.controller,
      {sc.metrics.late_from_s, sc.metrics.settle_tol_rad, sc.metrics.bound_limit, h});
  metrics.commit(n_steps);

  // Control: the only real-time thread. No allocation, lock, log or throw inside the loop.
  std::thread control([&] {
    prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
    pthread_setname_np(pthread_self(), "control");
    run_control_loop(tick, io, plan.start_mono, period_ns, plan.k_first, steps,
                     [&ep]() noexcept { return ep.peer_lost(); }, *o.stop);
  });
  if (o.try_realtime) {
    const RealtimeSetup rt = make_realtime(control.native_handle());
    if (rt.fifo_error != 0 && !o.quiet)
      std::fprintf(stderr, "%s: warning: SCHED_FIFO not available (%s); running SCHED_OTHER\n",
                   name, std::strerror(rt.fifo_error));
    if (rt.mlock_error != 0 && !o.quiet)
      std::fprintf(stderr, "%s: warning: mlockall failed (%s)\n", name,
                   std::strerror(rt.mlock_error));
  }

  // Publisher: DDS writes take locks, so they happen here, woken per sample. Stopped by a
  // signal, it ends with a last sample that says so and removes the writer: the peer holds at
  // once instead of driving on the ageing sample until its watchdog.
  std::thread publisher([&] {
    pthread_setname_np(pthread_self(), "publisher");
    transport::StateSample s;
    bool any = false;
    while (true) {
      sem_wait(&pub_sem);
      const bool finished = live.done.load();
      while (pub_q.pop(&s, 1) == 1) {
        ep.publish(s);
        any = true;
      }
      if (finished) {
        if (o.stop->load() && any) ep.announce_shutdown(s);
        return;
      }
    }
  });

  // Recorder: steps into the recording and the metrics, the shim's ground truth joined in.
  Recorder<N> recorder_work(o.side, ep.shim(), log_q, writer, metrics, figures);
  std::thread recorder([&] {
    pthread_setname_np(pthread_self(), "recorder");
    recorder_work.run(live.done);
  });

  status_loop(o, ep, live, plan.start_mono);
  control.join();
  publisher.join();
  recorder.join();
  writer.close();
  sem_destroy(&pub_sem);

  // Outputs beside the recording.
  const PacketCounts packets = write_packets_in(o.out_dir, figures, h);
  const metrics::Metrics m = metrics.finish();
  std::ofstream((fs::path(o.out_dir) / "metrics.json").string()) << metrics::to_json(m);
  SideReport report;
  report.options = &o;
  report.steps_run = live.k.load() + 1 - plan.k_first;
  report.first_step = plan.k_first;
  report.deadline_misses = tick.misses();
  report.log_dropped = tick.log_dropped();
  report.controller_seq_violations = loop.seq_violations();
  report.figures = &figures;
  report.packets = packets;
  report.safety = config::safety_for(sc, o.side);
  report.safety_counters = loop.supervisor().counters();
  report.step_s = h;
  report.endpoint = ep.counters();
  report.clock = ep.clock_estimate();
  report.shim = ep.shim().stats();
  report.peer_gone = ep.first_peer_gone();
  report.start_mono_ns = plan.start_mono;
  report.end_mono_ns = live.end_mono.load();
  report.hold_began = tick.hold_began();
  report.holds_seen = tick.holds_seen();
  report.hold_ended = tick.hold_ended();
  report.holds_ended = tick.holds_ended();
  report.rss_start_kb = rss_start_kb;
  std::ofstream((fs::path(o.out_dir) / "side.json").string()) << side_json(report);
  // Printed with --quiet too: it is a warning, not the status line. Before the last line, which
  // says how the run ended and is what a reader (and the tests) take as the run's summary.
  const std::string late = metrics::deadline_warning(
      report.steps_run > 0
          ? static_cast<double>(report.deadline_misses) / static_cast<double>(report.steps_run)
          : NAN,
      metrics::rt_floor());
  if (!late.empty()) std::fprintf(stderr, "%s: warning: %s\n", name, late.c_str());
  if (!o.quiet) std::fprintf(stderr, "%s\n", last_line(report, m, live.k.load()).c_str());
  return o.stop->load() ? 130 : 0;
}

}  // namespace

int run_side(const SideOptions& o) {
  if (o.scenario.dof == 2) return run_dof<2>(o);
  return run_dof<3>(o);
}

}  // namespace teleop::runtime

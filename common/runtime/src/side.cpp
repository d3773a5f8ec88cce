// The process around a SideLoop: threads, start handshake, recording, status, shutdown.
#include "teleop/runtime/side.hpp"

#include <pthread.h>
#include <sched.h>
#include <semaphore.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>
#include <vector>

#include "teleop/netem/spsc_ring.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/runtime/side_loop.hpp"
#include "teleop/sim/metrics.hpp"

namespace teleop::runtime {
namespace {

namespace fs = std::filesystem;

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

// The q-quantile; NaN (written as null) when there is nothing to take it of.
double pct(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, k > 0 ? k - 1 : 0)];
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

long resident_kb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

double tv_s(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

// When this side first saw the peer go, and how long after that its safe hold began (the first
// hold entry at or after the notice); null when the peer never went.
std::string peer_gone_json(const transport::PeerGoneNotice& g, std::int64_t start_mono,
                           std::int64_t end_mono, const std::int64_t* holds, std::size_t n) {
  // A peer that leaves after this side's loop ended (the normal end of a run) is not news.
  if (g.reason == transport::PeerGone::kNone || g.mono_ns > end_mono) return "null";
  double hold_after_ms = NAN;
  for (std::size_t i = 0; i < n; ++i) {
    if (holds[i] >= g.mono_ns) {
      hold_after_ms = static_cast<double>(holds[i] - g.mono_ns) * 1e-6;
      break;
    }
  }
  // Already holding (e.g. the age watchdog came first): the hold began before the notice.
  if (!std::isfinite(hold_after_ms) && n > 0 && holds[n - 1] < g.mono_ns) hold_after_ms = 0.0;
  return std::string("{\"reason\": \"") + transport::to_string(g.reason) +
         "\", \"t_s\": " + num(static_cast<double>(g.mono_ns - start_mono) * 1e-9) +
         ", \"unix_ns\": " + std::to_string(g.unix_ns) +
         ", \"hold_after_notice_ms\": " + num(hold_after_ms) + "}";
}

// Which signal stopped this side, and when (CLOCK_REALTIME); null when it ran to the end.
std::string stopped_json(const SideOptions& o) {
  const int sig = o.stop_signal ? o.stop_signal->load() : 0;
  if (!o.stop->load() || sig == 0) return "null";
  return std::string("{\"signal\": \"") + (sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "other") +
         "\", \"unix_ns\": " + std::to_string(o.stop_unix_ns ? o.stop_unix_ns->load() : 0) + "}";
}

// What the control thread shares with the status line (relaxed atomics only).
struct Live {
  std::atomic<std::int64_t> k{0};
  std::atomic<double> max_e{0.0}, delay_est_ms{0.0};
  std::atomic<std::uint64_t> misses{0};
  std::atomic<int> mode{0};  // control::SafetyMode
  std::atomic<std::uint64_t> holds{0}, limit_steps{0};
  std::atomic<bool> done{false};
  std::atomic<std::int64_t> end_mono{0};  // when the loop ended (CLOCK_MONOTONIC)
};

template <int N>
int run_dof(const SideOptions& o) {
  const bool master = o.side == transport::Side::kMaster;
  const char* name = transport::to_string(o.side);
  const config::Scenario& sc = o.scenario;
  const double h = sc.simulation.step_s;
  const std::int64_t steps = std::llround(sc.simulation.duration_s / h);
  const std::int64_t period_ns = std::llround(h * 1e9);

  SideLoop<N> loop;
  loop.configure(sc, master);
  fs::create_directories(o.out_dir);

  // The incoming direction's link: the master receives the backward one (dT_s), the slave the
  // forward one (dT_m).
  const config::DirectionConfig& in_dir = master ? sc.network.backward : sc.network.forward;
  transport::EndpointOptions eo;
  eo.domain = o.domain;
  eo.side = o.side;
  eo.peers = o.peers;
  eo.interfaces = o.interfaces;
  eo.shim.link = in_dir.link;
  eo.shim.scope = in_dir.all_traffic ? netem::Scope::kAll : netem::Scope::kUserData;
  eo.limits.dof = N;
  eo.clock.mode = o.clock_mode;
  eo.inject_clock_offset_ns = o.inject_clock_offset_ns;
  eo.security = o.security;
  const control::SafetyParams safety = config::safety_for(sc, master);
  if (safety.enabled) {
    eo.deadline_in_s = safety.watchdog_age_s;
    eo.deadline_out_s = config::safety_for(sc, !master).watchdog_age_s;
  }
  transport::SessionDigest mine;
  mine.side = name;
  mine.dof = N;
  mine.controller = config::to_string(sc.controller);
  mine.scenario_hash = transport::hash_text(sc.text);
  mine.scenario_name = sc.name;
  mine.software_version = "0.1.0";
  if (!o.quiet && o.security.enabled)
    std::fprintf(stderr, "%s: DDS-Security on (credentials in %s)\n", name, o.security.dir.c_str());
  transport::Endpoint ep(eo, mine);

  if (!o.quiet)
    std::fprintf(stderr, "%s: waiting for the %s (up to %.0f s)\n", name,
                 master ? "slave" : "master", o.wait_timeout_s);
  const auto timeout = std::chrono::milliseconds(static_cast<long>(o.wait_timeout_s * 1000));
  std::optional<transport::SessionDigest> peer = ep.wait_for_peer(timeout, *o.stop);
  if (o.stop->load()) return 130;
  if (!peer) {
    std::fprintf(stderr,
                 "%s: the %s did not appear within %.0f s (domain %d, peers %s); is it running and "
                 "reachable?\n",
                 name, master ? "slave" : "master", o.wait_timeout_s, o.domain,
                 o.peers.empty() ? "multicast" : o.peers.front().c_str());
    return 1;
  }
  if (peer->dof != mine.dof || peer->controller != mine.controller ||
      peer->scenario_hash != mine.scenario_hash) {
    std::fprintf(
        stderr,
        "%s: refusing the %s: it runs dof %u, controller %s, scenario '%s' (hash %016llx); "
        "this side runs dof %u, controller %s, scenario '%s' (hash %016llx)\n",
        name, peer->side.c_str(), peer->dof, peer->controller.c_str(), peer->scenario_name.c_str(),
        static_cast<unsigned long long>(peer->scenario_hash), mine.dof, mine.controller.c_str(),
        mine.scenario_name.c_str(), static_cast<unsigned long long>(mine.scenario_hash));
    ep.flush_session(std::chrono::seconds(3));  // let the other side see why
    return 2;
  }
  // From here on only this participant's state writer is heard (DESIGN.md section 6).
  ep.pin_peer(*peer);
  if (!ep.wait_matched(timeout, *o.stop)) {
    if (o.stop->load()) return 130;
    std::fprintf(stderr,
                 "%s: the %s's session was seen but its state topic never matched (%.0f s)\n", name,
                 peer->side.c_str(), o.wait_timeout_s);
    return 1;
  }
  // The common start. A fresh pair: the slave says it is ready (-1), the master proposes a
  // CLOCK_REALTIME instant, the slave adopts it, and both publish it. A side that restarts finds
  // the survivor's start and rejoins the running session at the current step (in the safe hold
  // until the survivor's samples are fresh).
  std::int64_t start_rt = 0;
  if (peer->start_unix_ns > 0) {
    start_rt = peer->start_unix_ns;
  } else if (master) {
    // Only once the slave is ready: a slow start on its side (DDS-Security's handshake) would
    // otherwise make it join late.
    if (!ep.wait_for_peer_start(-1, timeout, *o.stop)) {
      if (o.stop->load()) return 130;
      std::fprintf(stderr, "%s: the slave matched but never said it was ready (%.0f s)\n", name,
                   o.wait_timeout_s);
      return 1;
    }
    start_rt = ep.clock().now_ns() + static_cast<std::int64_t>(o.start_delay_s * 1e9);
  } else {
    mine.start_unix_ns = -1;
    ep.update_session(mine);
    peer = ep.wait_for_peer(timeout, *o.stop, /*with_start=*/true);
    if (!peer) {
      if (o.stop->load()) return 130;
      std::fprintf(stderr, "%s: the master matched but never proposed a start time (%.0f s)\n",
                   name, o.wait_timeout_s);
      return 1;
    }
    start_rt = peer->start_unix_ns;
  }
  mine.start_unix_ns = start_rt;
  ep.update_session(mine);
  const std::int64_t start_mono = mono_ns() + (start_rt - ep.clock().now_ns());
  ep.set_session_clock(start_mono, period_ns);
  // Joining late: the first step far enough ahead to set up the threads and lock the memory
  // (0.5 s).
  const std::int64_t now0 = mono_ns();
  const std::int64_t k_first =
      now0 < start_mono ? 0
                        : std::min<std::int64_t>(
                              (now0 + 500'000'000 - start_mono + period_ns - 1) / period_ns, steps);
  const bool rejoin = k_first > 0;
  if (k_first >= steps) {
    std::fprintf(stderr, "%s: the %s's session (started %.1f s ago) is already over\n", name,
                 peer->side.c_str(), static_cast<double>(mono_ns() - start_mono) * 1e-9);
    return 1;
  }
  // t = 0 of the incoming link's model is the common start, as in teleop-sim (steady_clock is
  // CLOCK_MONOTONIC on Linux).
  ep.shim().set_epoch(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(start_mono)));
  if (!o.quiet && rejoin)
    std::fprintf(stderr, "%s: rejoining the %s's running session at t = %.3f s of %.1f s\n", name,
                 peer->side.c_str(), static_cast<double>(k_first) * h, sc.simulation.duration_s);
  else if (!o.quiet)
    std::fprintf(stderr, "%s: matched the %s; running %.1f s from t0 in %.2f s\n", name,
                 peer->side.c_str(), sc.simulation.duration_s,
                 static_cast<double>(start_rt - ep.clock().now_ns()) * 1e-9);

  recording::HeaderInfo header;
  header.software_version = mine.software_version;
  header.producer = std::string("teleop-") + name;
  header.scenario_path = sc.source_path;
  header.scenario_text = sc.text;
  header.controller = mine.controller;
  header.dof = N;
  header.step_s = h;
  header.seed = in_dir.link.seed;
  header.start_unix_ns = start_rt;
  header.late_from_s = sc.metrics.late_from_s;
  header.settle_tol_rad = sc.metrics.settle_tol_rad;
  header.bound_limit = sc.metrics.bound_limit;
  header.log_period_s = sc.simulation.log_period_s;
  recording::Writer writer((fs::path(o.out_dir) / "recording.pb").string(), header);

  netem::SpscRing<transport::StateSample> pub_q(1024);
  netem::SpscRing<StepLog> log_q(16384);
  sem_t pub_sem;
  sem_init(&pub_sem, 0, 0);
  Live live;
  std::uint64_t log_dropped = 0;
  // When the safe hold began (CLOCK_MONOTONIC), for the delay from a peer's exit to the hold.
  std::array<std::int64_t, 64> hold_began_mono{};
  std::size_t holds_seen = 0;

  // Control thread: the only real-time one. No allocation, lock, log or throw inside the loop.
  std::thread control([&] {
    prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
    pthread_setname_np(pthread_self(), "control");
    transport::StateSample out;
    StepLog log;
    std::int64_t misses = 0;
    control::SafetyMode prev_mode = control::SafetyMode::kNormal;
    for (std::int64_t k = k_first; k < steps; ++k) {
      const std::int64_t deadline = start_mono + k * period_ns;
      const timespec ts = to_timespec(deadline);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
      const std::int64_t now = mono_ns();
      const std::int64_t lateness = now - deadline;
      if (lateness > period_ns) ++misses;
      loop.step(k, now, ep.peer_lost(), ep.inbox(), out, log);
      log.lateness_ns = lateness;
      if (log.mode == control::SafetyMode::kHold && prev_mode != control::SafetyMode::kHold &&
          holds_seen < hold_began_mono.size())
        hold_began_mono[holds_seen++] = now;
      prev_mode = log.mode;
      if (pub_q.push(out)) sem_post(&pub_sem);
      if (!log_q.push(log)) ++log_dropped;
      double me = 0.0;
      for (int j = 0; j < N; ++j) me = std::max(me, std::abs(log.e[j]));
      live.k.store(k, std::memory_order_relaxed);
      live.max_e.store(me, std::memory_order_relaxed);
      live.delay_est_ms.store(static_cast<double>(log.delay_est_ns) * 1e-6,
                              std::memory_order_relaxed);
      live.misses.store(static_cast<std::uint64_t>(misses), std::memory_order_relaxed);
      const control::SafetyCounters& sc_n = loop.supervisor().counters();
      live.mode.store(static_cast<int>(log.mode), std::memory_order_relaxed);
      live.holds.store(sc_n.hold_entries, std::memory_order_relaxed);
      live.limit_steps.store(
          sc_n.torque_limit_steps + sc_n.velocity_limit_steps + sc_n.position_limit_steps,
          std::memory_order_relaxed);
      if (o.stop->load(std::memory_order_relaxed)) break;
    }
    live.end_mono.store(mono_ns());
    live.done.store(true);
    sem_post(&pub_sem);
  });
  if (o.try_realtime) {
    sched_param sp{};
    sp.sched_priority = 80;
    const int rc = pthread_setschedparam(control.native_handle(), SCHED_FIFO, &sp);
    if (rc != 0 && !o.quiet)
      std::fprintf(stderr, "%s: warning: SCHED_FIFO not available (%s); running SCHED_OTHER\n",
                   name, std::strerror(rc));
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 && !o.quiet)
      std::fprintf(stderr, "%s: warning: mlockall failed (%s)\n", name, std::strerror(errno));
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
      while (pub_q.pop(&s, 1) == 1) {
        ep.publish(s);
        any = true;
      }
      if (live.done.load()) {
        while (pub_q.pop(&s, 1) == 1) {
          ep.publish(s);
          any = true;
        }
        if (o.stop->load() && any) ep.announce_shutdown(s);
        return;
      }
    }
  });

  // Recorder: steps into the recording (flushed every 50 ms), the shim's ground truth joined in.
  std::vector<netem::GroundTruth> truth;
  // Every per-step and per-datagram figure kept for the end of the run is committed here, at the
  // start (resized then cleared: the pages are touched), so resident memory does not grow during
  // the run: about 100 B per step, 36 MB for 10 minutes.
  auto commit = [](auto& v, std::size_t n) {
    v.resize(n);
    v.clear();
  };
  const std::size_t n_steps = static_cast<std::size_t>(steps - k_first) + 16;
  std::vector<double> est_err_ms, true_ms, est_ms, lateness_us;
  commit(truth, 2 * n_steps + 4096);  // both-way state, duplicates, the session topic
  commit(est_err_ms, n_steps);
  commit(true_ms, n_steps);
  commit(est_ms, n_steps);
  commit(lateness_us, n_steps);
  const long rss_start_kb = resident_kb();
  sim::MetricsAccumulator metrics(
      mine.controller,
      {sc.metrics.late_from_s, sc.metrics.settle_tol_rad, sc.metrics.bound_limit, h});
  metrics.commit(n_steps);
  std::thread recorder([&] {
    pthread_setname_np(pthread_self(), "recorder");
    constexpr std::size_t kSn = 1 << 14;  // writer SN -> true delay, recent samples
    std::vector<std::uint64_t> sn_key(kSn, 0);
    std::vector<double> sn_delay(kSn, NAN);
    std::vector<netem::GroundTruth> gt(4096);
    std::vector<StepLog> batch(512);
    recording::StepRecord rec;
    rec.resize(N);
    auto last_flush = std::chrono::steady_clock::now();
    while (true) {
      const bool finished = live.done.load();
      while (std::size_t n = ep.shim().drain(gt.data(), gt.size())) {
        for (std::size_t i = 0; i < n; ++i) {
          truth.push_back(gt[i]);
          if (gt[i].drop == netem::DropReason::kNone && !gt[i].duplicate) {
            sn_key[gt[i].writer_sn % kSn] = gt[i].writer_sn;
            sn_delay[gt[i].writer_sn % kSn] =
                static_cast<double>(gt[i].due_ns - gt[i].arrival_ns) * 1e-9;
          }
        }
      }
      const std::size_t n = log_q.pop(batch.data(), batch.size());
      for (std::size_t i = 0; i < n; ++i) {
        const StepLog& l = batch[i];
        rec.t = l.t;
        std::vector<double>& q = master ? rec.qm : rec.qs;
        std::vector<double>& dq = master ? rec.dqm : rec.dqs;
        std::vector<double>& e = master ? rec.em : rec.es;
        std::vector<double>& de = master ? rec.dem : rec.des;
        std::vector<double>& S = master ? rec.sm : rec.ss;
        std::vector<double>& F = master ? rec.fm : rec.fs;
        std::vector<double>& ext = master ? rec.fh : rec.fe;
        for (int j = 0; j < N; ++j) {
          q[j] = l.q[j];
          dq[j] = l.dq[j];
          e[j] = l.e[j];
          de[j] = l.de[j];
          S[j] = l.S[j];
          F[j] = l.F[j];
          ext[j] = l.ext[j];
        }
        // The incoming direction's delay of the sample in use: true (the shim) and estimated.
        double dt_true = NAN;
        const std::size_t slot = l.remote_writer_sn % kSn;
        if (l.have_remote && sn_key[slot] == l.remote_writer_sn) dt_true = sn_delay[slot];
        const double dt_est = l.have_remote ? static_cast<double>(l.delay_est_ns) * 1e-9 : NAN;
        (master ? rec.dts : rec.dtm) = l.have_remote ? dt_true : 0.0;
        rec.dt_est_s = dt_est;
        rec.dt_true_s = dt_true;
        rec.offset_est_s = static_cast<double>(l.offset_est_ns) * 1e-9;
        rec.lateness_s = static_cast<double>(l.lateness_ns) * 1e-9;
        rec.remote_seq = l.have_remote ? static_cast<std::int64_t>(l.remote_seq) : -1;
        (master ? rec.wm_norm : rec.ws_norm) = l.w_norm;
        (master ? rec.mode_m : rec.mode_s) = static_cast<int>(l.mode);
        (master ? rec.limits_m : rec.limits_s) = l.limit_flags;
        writer.write(rec);
        metrics.add(rec);
        lateness_us.push_back(static_cast<double>(l.lateness_ns) * 1e-3);
        if (l.new_remote) est_ms.push_back(dt_est * 1e3);
        if (l.new_remote && std::isfinite(dt_true)) {
          est_err_ms.push_back(std::abs(dt_est - dt_true) * 1e3);
          true_ms.push_back(dt_true * 1e3);
        }
      }
      const auto now = std::chrono::steady_clock::now();
      // Every 50 ms: after a SIGKILL the file reads back to within 100 ms of the end.
      if (now - last_flush >= std::chrono::milliseconds(50)) {
        writer.flush();
        last_flush = now;
      }
      if (finished && n == 0) return;
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // nothing queued
    }
  });

  // Status line, 2 Hz, on stderr.
  const char* other = master ? "slave" : "master";
  bool told_gone = false;
  while (!live.done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (o.quiet || mono_ns() < start_mono) continue;
    if (const transport::PeerGoneNotice g = ep.first_peer_gone();
        !told_gone && g.reason != transport::PeerGone::kNone) {
      told_gone = true;
      std::fprintf(stderr, "%s: the %s left at t = %.3f s (%s); holding until it rejoins\n", name,
                   other, static_cast<double>(g.mono_ns - start_mono) * 1e-9,
                   transport::to_string(g.reason));
    }
    const transport::EndpointCounters c = ep.counters();
    const transport::ClockSyncEstimate ce = ep.clock_estimate();
    const netem::ShimStats ss = ep.shim().stats();
    std::fprintf(stderr,
                 "%s t=%6.1f/%.0f s |e|max %.4f rad  dT_est %6.1f ms  offset %+7.2f ms  rx %llu  "
                 "rejected %llu  shim drop %llu  misses %llu  holds %llu  limits %llu%s%s\n",
                 name, static_cast<double>(live.k.load()) * h, sc.simulation.duration_s,
                 live.max_e.load(), live.delay_est_ms.load(),
                 static_cast<double>(ce.offset_ns) * 1e-6,
                 static_cast<unsigned long long>(c.accepted),
                 static_cast<unsigned long long>(c.rejected_total()),
                 static_cast<unsigned long long>(ss.dropped),
                 static_cast<unsigned long long>(live.misses.load()),
                 static_cast<unsigned long long>(live.holds.load()),
                 static_cast<unsigned long long>(live.limit_steps.load()),
                 live.mode.load() == 0 ? ""
                 : live.mode.load() == 1 ? "  SAFE HOLD"
                                         : "  resuming",
                 ep.peer_alive() ? "" : "  (peer gone)");
  }
  control.join();
  publisher.join();
  recorder.join();
  writer.close();
  sem_destroy(&pub_sem);

  // Outputs beside the recording: this side's metrics, counters, and the incoming packets'
  // fates in the netem trace format (replayable in teleop-sim packet mode).
  // The state writer's datagrams (the writer with the most of them; the session topic has a few):
  // RTPS sequence number n carries step n - 1, sent at t = (n - 1) h, the time teleop-sim sends it.
  std::map<std::uint32_t, std::size_t> per_writer;
  for (const netem::GroundTruth& g : truth) ++per_writer[g.writer_entity];
  std::uint32_t state_writer = 0;
  std::size_t most = 0;
  for (const auto& [entity, count] : per_writer) {
    if (count > most) {
      most = count;
      state_writer = entity;
    }
  }
  std::vector<netem::TraceRow> trace;
  std::uint64_t delivered = 0, dropped = 0;
  for (const netem::GroundTruth& g : truth) {
    if (g.duplicate || g.writer_entity != state_writer || g.writer_sn == 0) continue;
    const bool drop = g.drop != netem::DropReason::kNone;
    (drop ? dropped : delivered)++;
    trace.push_back({static_cast<double>(g.writer_sn - 1) * h,
                     drop ? 0.0 : static_cast<double>(g.due_ns - g.arrival_ns) * 1e-9, drop});
  }
  std::sort(trace.begin(), trace.end(), [](const netem::TraceRow& a, const netem::TraceRow& b) {
    return a.t_send_s < b.t_send_s;
  });
  if (!trace.empty()) netem::save_trace((fs::path(o.out_dir) / "packets_in.csv").string(), trace);
  const sim::Metrics m = metrics.finish();
  std::ofstream((fs::path(o.out_dir) / "metrics.json").string()) << sim::to_json(m);
  const transport::EndpointCounters c = ep.counters();
  const transport::ClockSyncEstimate ce = ep.clock_estimate();
  const netem::ShimStats ss = ep.shim().stats();
  std::uint64_t misses = live.misses.load();
  const double steps_run = static_cast<double>(live.k.load() + 1 - k_first);
  const control::SafetyCounters sf = loop.supervisor().counters();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::ofstream side((fs::path(o.out_dir) / "side.json").string());
  side << "{\n  \"side\": \"" << name << "\",\n"
       << "  \"steps\": " << static_cast<long long>(steps_run) << ",\n"
       << "  \"deadline_misses\": " << misses << ",\n"
       << "  \"deadline_miss_ratio\": " << num(static_cast<double>(misses) / steps_run) << ",\n"
       << "  \"loop_lateness_us\": {\"p50\": " << num(pct(lateness_us, 0.5))
       << ", \"p99\": " << num(pct(lateness_us, 0.99))
       << ", \"max\": " << num(pct(lateness_us, 1.0)) << "},\n"
       << "  \"delay_in_ms\": {\"p50\": " << num(pct(true_ms, 0.5))
       << ", \"p99\": " << num(pct(true_ms, 0.99)) << ", \"max\": " << num(pct(true_ms, 1.0))
       << "},\n"
       << "  \"delay_est_ms\": {\"p50\": " << num(pct(est_ms, 0.5))
       << ", \"p99\": " << num(pct(est_ms, 0.99)) << "},\n"
       << "  \"delay_est_error_ms\": {\"p50\": " << num(pct(est_err_ms, 0.5))
       << ", \"p99\": " << num(pct(est_err_ms, 0.99)) << "},\n"
       << "  \"loss_in\": "
       << num(delivered + dropped
                  ? static_cast<double>(dropped) / static_cast<double>(delivered + dropped)
                  : 0.0)
       << ",\n"
       << "  \"samples_received\": " << c.received << ",\n"
       << "  \"first_step\": " << k_first << ",\n"
       << "  \"controller_seq_violations\": " << loop.seq_violations() << ",\n"
       << "  \"safety\": {\"watchdog_age_s\": " << num(safety.watchdog_age_s)
       << ", \"hold_entries\": " << sf.hold_entries << ", \"hold_s\": "
       << num(static_cast<double>(sf.hold_steps) * h) << ", \"resumes\": " << sf.resumes
       << ", \"torque_limit_steps\": " << sf.torque_limit_steps
       << ", \"velocity_limit_steps\": " << sf.velocity_limit_steps
       << ", \"position_limit_steps\": " << sf.position_limit_steps
       << ", \"dds_deadline_missed\": " << c.deadline_missed
       << ", \"dds_liveliness_lost\": " << c.liveliness_lost << "},\n"
       << "  \"peer_gone\": " << peer_gone_json(ep.first_peer_gone(), start_mono, live.end_mono.load(),
                                               hold_began_mono.data(), holds_seen)
       << ",\n"
       << "  \"stopped\": " << stopped_json(o) << ",\n"
       << "  \"foreign_sessions\": " << c.foreign_sessions << ",\n"
       << "  \"peer_adoptions\": " << c.peer_adoptions << ",\n"
       << "  \"samples_rejected\": " << c.rejected_total() << ",\n"
       << "  \"rejected\": {";
  for (int r = 1; r < transport::kRejectKinds; ++r) {
    side << (r > 1 ? ", " : "") << "\"" << transport::to_string(static_cast<transport::Reject>(r))
         << "\": " << c.rejected[static_cast<size_t>(r)];
  }
  side << "},\n"
       << "  \"clock_mode\": \""
       << (o.clock_mode == transport::ClockMode::kEstimate ? "estimate" : "assume_synchronized")
       << "\",\n"
       << "  \"clock_offset_est_ms\": " << num(static_cast<double>(ce.offset_ns) * 1e-6) << ",\n"
       << "  \"clock_offset_bound_ms\": " << num(static_cast<double>(ce.asymmetry_bound_ns) * 1e-6)
       << ",\n"
       << "  \"clock_round_trip_ms\": " << num(static_cast<double>(ce.round_trip_ns) * 1e-6)
       << ",\n"
       << "  \"injected_clock_offset_ms\": "
       << num(static_cast<double>(o.inject_clock_offset_ns) * 1e-6) << ",\n"
       << "  \"shim\": {\"datagrams\": " << ss.user_datagrams << ", \"dropped\": " << ss.dropped
       << ", \"duplicated\": " << ss.duplicated << ", \"released_late\": " << ss.released_late
       << ", \"queue_high_water\": " << ss.queue_high_water << "},\n"
       << "  \"cpu_user_s\": " << num(tv_s(ru.ru_utime)) << ",\n"
       << "  \"cpu_system_s\": " << num(tv_s(ru.ru_stime)) << ",\n"
       << "  \"resident_kb\": {\"start\": " << rss_start_kb << ", \"end\": " << resident_kb()
       << ", \"max\": " << ru.ru_maxrss << "},\n"
       << "  \"log_dropped\": " << log_dropped << "\n}\n";
  if (!o.quiet) {
    std::fprintf(stderr,
                 "%s: done, %lld steps, %llu deadline misses, rms_error_late %.4f rad (this side), "
                 "rejected %llu; wrote %s\n",
                 name, static_cast<long long>(steps_run), static_cast<unsigned long long>(misses),
                 m.rms_error_late_rad, static_cast<unsigned long long>(c.rejected_total()),
                 o.out_dir.c_str());
  }
  return o.stop->load() ? 130 : 0;
}

}  // namespace

int run_side(const SideOptions& o) {
  if (o.scenario.dof == 2) return run_dof<2>(o);
  return run_dof<3>(o);
}

}  // namespace teleop::runtime

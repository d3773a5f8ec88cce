// The recorder thread of one side (DESIGN.md section 5): drains the control thread's log records
// into the recording (flushed every 50 ms) and the metrics, joining the shim's ground truth (the
// true transport delay of the sample in use) and keeping the figures the outputs need.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "teleop/core/spsc_ring.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/netem/shim.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/runtime/side_loop.hpp"

namespace teleop::runtime {

/// What the recorder kept for the end of the run.
struct RunFigures {
  std::vector<netem::GroundTruth> truth;  ///< every datagram's fate (both topics)
  std::vector<double> est_err_ms;  ///< |estimated - true| delay, each new sample once
  std::vector<double> true_ms;     ///< the true transport delay, each new sample once
  std::vector<double> est_ms;      ///< the estimated delay, each new sample once
  std::vector<double> lateness_us; ///< the control loop's wake-up lateness, every step

  /// Commits memory for `steps` steps (resized then cleared: the pages are touched), so that
  /// resident memory does not grow during the run: about 100 B per step.
  void commit(std::size_t steps) {
    auto c = [](auto& v, std::size_t n) {
      v.resize(n);
      v.clear();
    };
    c(truth, 2 * steps + 4096);  // both-way state, duplicates, the session topic
    c(est_err_ms, steps);
    c(true_ms, steps);
    c(est_ms, steps);
    c(lateness_us, steps);
  }
};

template <int N>
class Recorder {
 public:
  Recorder(Side side, netem::Shim& shim, SpscRing<StepLog>& log_q, recording::Writer& writer,
           metrics::MetricsAccumulator& metrics, RunFigures& figures)
      : master_(side == Side::kMaster),
        shim_(shim),
        log_q_(log_q),
        writer_(writer),
        metrics_(metrics),
        fig_(figures) {}

  /// Runs until `done` is set and everything queued is written.
  void run(const std::atomic<bool>& done) {
    std::vector<netem::GroundTruth> gt(4096);
    std::vector<StepLog> batch(512);
    recording::StepRecord rec;
    rec.resize(N);
    // The direction this side sends it never sees arrive: unknown (NaN, null in metrics.json),
    // not a delay of 0. teleop-report's merge takes each direction from its receiver.
    const recording::SideFields& outgoing = recording::side_fields(!master_);
    rec.*outgoing.age_in = NAN;
    rec.*outgoing.transport_in = NAN;
    auto last_flush = std::chrono::steady_clock::now();
    while (true) {
      const bool finished = done.load();
      while (std::size_t n = shim_.drain(gt.data(), gt.size())) {
        for (std::size_t i = 0; i < n; ++i) note_truth(gt[i]);
      }
      const std::size_t n = log_q_.pop(batch.data(), batch.size());
      for (std::size_t i = 0; i < n; ++i) record(batch[i], rec);
      const auto now = std::chrono::steady_clock::now();
      // Every 50 ms: after a SIGKILL the file reads back to within 100 ms of the end.
      if (now - last_flush >= std::chrono::milliseconds(50)) {
        writer_.flush();
        last_flush = now;
      }
      if (finished && n == 0) return;
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // nothing queued
    }
  }

 private:
  static constexpr std::size_t kSn = 1 << 14;  // writer SN -> true delay, recent samples

  void note_truth(const netem::GroundTruth& g) {
    fig_.truth.push_back(g);
    if (g.drop == netem::DropReason::kNone && !g.duplicate) {
      sn_key_[g.writer_sn % kSn] = g.writer_sn;
      sn_delay_[g.writer_sn % kSn] = static_cast<double>(g.due_ns - g.arrival_ns) * 1e-9;
    }
  }

  void record(const StepLog& l, recording::StepRecord& rec) {
    rec.t = l.t;
    const recording::SideFields& f = recording::side_fields(master_);
    for (int j = 0; j < N; ++j) {
      (rec.*f.q)[j] = l.q[j];
      (rec.*f.dq)[j] = l.dq[j];
      (rec.*f.e)[j] = l.e[j];
      (rec.*f.de)[j] = l.de[j];
      (rec.*f.S)[j] = l.S[j];
      (rec.*f.F)[j] = l.F[j];
      (rec.*f.ext)[j] = l.ext[j];
    }
    // The incoming direction's sample in use: its true transport delay (the shim's ground truth)
    // and the estimate; its age at use, t - t_send (the paper's dT(t)), true and estimated.
    double dt_true = NAN;
    const std::size_t slot = l.remote_writer_sn % kSn;
    if (l.have_remote && sn_key_[slot] == l.remote_writer_sn) dt_true = sn_delay_[slot];
    const double dt_est = l.have_remote ? static_cast<double>(l.delay_est_ns) * 1e-9 : NAN;
    const double age_true = l.have_remote ? l.held_s + dt_true : NAN;
    rec.*f.age_in = age_true;
    rec.*f.transport_in = dt_true;
    rec.dt_est_s = dt_est;
    rec.dt_true_s = dt_true;
    rec.offset_est_s = static_cast<double>(l.offset_est_ns) * 1e-9;
    rec.lateness_s = static_cast<double>(l.lateness_ns) * 1e-9;
    rec.remote_seq = l.have_remote ? static_cast<std::int64_t>(l.remote_seq) : -1;
    rec.*f.w_norm = l.w_norm;
    rec.*f.mode = static_cast<int>(l.mode);
    rec.*f.limits = l.limit_flags;
    writer_.write(rec);
    metrics_.add(rec);
    fig_.lateness_us.push_back(static_cast<double>(l.lateness_ns) * 1e-3);
    if (l.new_remote) fig_.est_ms.push_back(dt_est * 1e3);
    if (l.new_remote && std::isfinite(dt_true)) {
      fig_.est_err_ms.push_back(std::abs(dt_est - dt_true) * 1e3);
      fig_.true_ms.push_back(dt_true * 1e3);
    }
  }

  bool master_;
  netem::Shim& shim_;
  SpscRing<StepLog>& log_q_;
  recording::Writer& writer_;
  metrics::MetricsAccumulator& metrics_;
  RunFigures& fig_;
  std::vector<std::uint64_t> sn_key_ = std::vector<std::uint64_t>(kSn, 0);
  std::vector<double> sn_delay_ = std::vector<double>(kSn, NAN);
};

}  // namespace teleop::runtime

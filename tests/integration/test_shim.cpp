// The netem shim on real Fast DDS traffic: two participants over UDPv4 on loopback, 1 kHz
// JointState samples, the receiver's transport through the shim. Every delay is checked against
// what the sample really took (receive minus send time, one host, one clock).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "dds_pair.hpp"
#include "teleop/core/quantile.hpp"

namespace teleop::netem {
namespace {

using testing::DdsPair;
using testing::Received;

constexpr std::uint64_t kSamples = 3000;  // 3 s at 1 kHz
constexpr auto kPeriod = std::chrono::milliseconds(1);

int domain_for(int test) { return teleop::testing::domain_id(test, 12); }

std::string topic_name(const char* name) {
  return std::string("shim_") + name + "_" + std::to_string(getpid());
}

double percentile(const std::vector<double>& v, double q) { return teleop::quantile(v, q); }

struct RunResult {
  std::vector<Received> received;
  std::vector<GroundTruth> truth;  // in release/drop order
  ShimStats stats;
};

// Released datagrams that a BEST_EFFORT reader delivers: those newer than every earlier release.
size_t deliverable(const std::vector<GroundTruth>& truth, size_t* overtaken = nullptr) {
  std::uint64_t newest = 0;
  size_t n = 0, old = 0;
  for (const GroundTruth& g : truth) {
    if (g.drop != DropReason::kNone) continue;
    if (g.writer_sn > newest) {
      newest = g.writer_sn;
      ++n;
    } else {
      ++old;
    }
  }
  if (overtaken) *overtaken = old;
  return n;
}

RunResult run_through_shim(const ShimOptions& opt, int test, const char* name,
                           std::uint64_t samples = kSamples) {
  Shim shim(opt);
  RunResult r;
  {
    DdsPair pair(domain_for(test), topic_name(name), &shim);
    EXPECT_TRUE(pair.wait_matched(std::chrono::seconds(10))) << "discovery timed out";
    pair.publish_paced(samples, kPeriod);
    // Explicit wait: every user datagram released or dropped (bounded by the largest delay).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      const ShimStats s = shim.stats();
      if (s.user_datagrams >= samples &&
          s.released + s.dropped + s.dropped_queue_full >= s.user_datagrams + s.duplicated)
        break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    // Every release is now handed to Fast DDS; wait explicitly for the ones a BEST_EFFORT
    // reader keeps (those newer than all released before them).
    std::vector<GroundTruth> buf(4096);
    while (size_t n = shim.drain(buf.data(), buf.size())) {
      r.truth.insert(r.truth.end(), buf.begin(), buf.begin() + static_cast<long>(n));
    }
    const size_t expected = deliverable(r.truth);
    pair.wait_received(std::chrono::seconds(3), [&](size_t n) { return n >= expected; });
    r.received = pair.received();
  }
  r.stats = shim.stats();
  return r;
}

// |measured - recorded| per received sample, joined on the RTPS sequence number.
std::vector<double> delay_errors_ms(const RunResult& r,
                                    std::vector<double>* measured_ms = nullptr) {
  std::map<std::uint64_t, const GroundTruth*> by_sn;
  for (const GroundTruth& g : r.truth) {
    if (g.drop == DropReason::kNone && !g.duplicate) by_sn[g.writer_sn] = &g;
  }
  std::vector<double> err;
  for (const Received& s : r.received) {
    auto it = by_sn.find(s.writer_sn);
    if (it == by_sn.end()) continue;
    const double measured = static_cast<double>(s.t_recv_ns - s.t_send_ns) * 1e-6;
    const double recorded = static_cast<double>(it->second->due_ns - it->second->arrival_ns) * 1e-6;
    err.push_back(std::abs(measured - recorded));
    if (measured_ms) measured_ms->push_back(measured);
  }
  return err;
}

ShimOptions options(const DelayModelConfig& delay) {
  ShimOptions o;
  o.link.delay = delay;
  o.interfaces = {"127.0.0.1"};
  return o;
}

DelayModelConfig constant(double s) {
  DelayModelConfig d;
  d.kind = DelayModelConfig::Kind::kConstant;
  d.constant_s = s;
  d.min_s = 0.0;
  return d;
}

// What a sample experienced equals what the shim recorded within 2 ms for 95 % of the samples.
// The tail is the host's scheduling (preempted threads on a shared VM), measured and reported by
// bench_shim, not asserted here; a wrong delay would move every percentile.
constexpr double kPreciseMs = 2.0, kPreciseQuantile = 0.95;

TEST(Shim, ConstantDelayMatchesWhatSamplesExperienced) {
  const RunResult r = run_through_shim(options(constant(0.3)), 1, "const");
  std::vector<double> measured;
  const std::vector<double> err = delay_errors_ms(r, &measured);
  ASSERT_GT(err.size(), kSamples * 95 / 100) << "samples lost on a lossless link";
  EXPECT_LE(percentile(err, kPreciseQuantile), kPreciseMs);
  EXPECT_NEAR(percentile(measured, 0.5), 300.0, 2.0);
  EXPECT_EQ(r.stats.dropped, 0u);
  EXPECT_GE(r.stats.queue_high_water, 250u);  // ~300 datagrams in flight
  std::printf(
      "constant 0.3 s: n = %zu, |measured - recorded| p50 %.3f ms p99 %.3f ms max %.3f ms\n",
      err.size(), percentile(err, 0.5), percentile(err, 0.99), percentile(err, 1.0));
}

TEST(Shim, PaperJitterMatchesWhatSamplesExperienced) {
  ShimOptions o = options(DelayModelConfig::paper_forward());
  const RunResult r = run_through_shim(o, 2, "paper");
  std::vector<double> measured;
  const std::vector<double> err = delay_errors_ms(r, &measured);
  ASSERT_GT(err.size(), 100u);
  EXPECT_LE(percentile(err, kPreciseQuantile), kPreciseMs);
  // The delays spread over hundreds of ms, as the paper's model does.
  EXPECT_GT(percentile(measured, 0.95) - percentile(measured, 0.05), 150.0);
  std::printf(
      "paper jitter: delivered %zu of %llu, |err| p99 %.3f ms, delay p5 %.0f p50 %.0f p95 %.0f "
      "ms\n",
      err.size(), static_cast<unsigned long long>(kSamples), percentile(err, 0.99),
      percentile(measured, 0.05), percentile(measured, 0.5), percentile(measured, 0.95));
}

TEST(Shim, ReplayedTraceIsApplied) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("trace_" + std::to_string(getpid()) + ".csv"))
          .string();
  std::vector<TraceRow> rows;
  for (int k = 0; k < 60; ++k) {
    const double t = 0.1 * k;
    rows.push_back({t, k % 10 == 9 ? 0.0 : 0.02 + 0.01 * (k % 5), k % 10 == 9});
  }
  save_trace(path, rows);
  ShimOptions o = options(constant(0.0));
  o.link.trace = load_trace(path);
  o.link.reorder = ReorderMode::kFifo;
  const RunResult r = run_through_shim(o, 3, "trace");
  std::filesystem::remove(path);
  const std::vector<double> err = delay_errors_ms(r);
  ASSERT_GT(err.size(), 1000u);
  EXPECT_LE(percentile(err, kPreciseQuantile), kPreciseMs);
  // Each recorded delay is the trace's value at its arrival time (a step function).
  size_t checked = 0, dropped = 0;
  for (const GroundTruth& g : r.truth) {
    const double t = static_cast<double>(g.arrival_ns) * 1e-9;
    size_t k = 0;
    while (k + 1 < rows.size() && rows[k + 1].t_send_s <= t) ++k;
    if (rows[k].drop) {
      EXPECT_EQ(g.drop, DropReason::kTrace);
      ++dropped;
      continue;
    }
    if (g.drop != DropReason::kNone) continue;
    const double recorded = static_cast<double>(g.due_ns - g.arrival_ns) * 1e-9;
    // fifo may hold a datagram behind the previous one's due time: never earlier than the trace.
    EXPECT_GE(recorded, rows[k].delay_s - 1e-9);
    if (std::abs(recorded - rows[k].delay_s) < 1e-6) ++checked;
  }
  EXPECT_GT(checked, 1500u);
  EXPECT_GT(dropped, 100u);
}

TEST(Shim, BernoulliLossInsideItsBinomialInterval) {
  ShimOptions o = options(constant(0.01));
  o.link.loss.kind = LossKind::kBernoulli;
  o.link.loss.probability = 0.2;
  o.link.reorder = ReorderMode::kFifo;
  const RunResult r = run_through_shim(o, 4, "loss");
  const double n = static_cast<double>(r.stats.user_datagrams);
  ASSERT_GE(n, static_cast<double>(kSamples));
  const double lost = static_cast<double>(kSamples) - static_cast<double>(r.received.size());
  const double p = lost / static_cast<double>(kSamples);
  const double half = 3.29 * std::sqrt(0.2 * 0.8 / static_cast<double>(kSamples));  // 99.9 %
  EXPECT_NEAR(p, 0.2, half) << "measured loss " << p;
  // The ground truth agrees with what was missing.
  EXPECT_EQ(static_cast<double>(r.stats.dropped), lost);
}

TEST(Shim, FifoNeverReorders) {
  ShimOptions o = options(DelayModelConfig::paper_forward());
  o.link.reorder = ReorderMode::kFifo;
  const RunResult r = run_through_shim(o, 5, "fifo");
  std::uint64_t prev = 0;
  size_t releases = 0;
  for (const GroundTruth& g : r.truth) {
    if (g.drop != DropReason::kNone) continue;
    EXPECT_GT(g.writer_sn, prev) << "released out of order";
    prev = g.writer_sn;
    ++releases;
  }
  EXPECT_EQ(releases, kSamples);
  // Nothing overtakes, so Fast DDS best-effort drops nothing: every sample arrives, in order.
  ASSERT_EQ(r.received.size(), kSamples);
  for (size_t k = 1; k < r.received.size(); ++k)
    EXPECT_GT(r.received[k].writer_sn, r.received[k - 1].writer_sn);
}

TEST(Shim, IndependentJitterReordersAndDdsDropsTheOvertaken) {
  ShimOptions o = options(DelayModelConfig::paper_forward());
  o.link.reorder = ReorderMode::kIndependent;
  const RunResult r = run_through_shim(o, 6, "indep");
  // From the ground truth: a released datagram reaches the application only if it is newer than
  // every one released before it (a BEST_EFFORT reader drops older samples).
  size_t reordered = 0;
  const size_t expected = deliverable(r.truth, &reordered);
  EXPECT_GT(reordered, 100u) << "the paper's jitter with independent delays must reorder";
  const double got = static_cast<double>(r.received.size());
  EXPECT_NEAR(got, static_cast<double>(expected), 0.01 * static_cast<double>(expected) + 2)
      << "received " << got << ", ground truth predicts " << expected;
  std::printf("independent: released %zu, overtaken %zu, predicted delivered %zu, delivered %zu\n",
              expected + reordered, reordered, expected, r.received.size());
}

TEST(Shim, SameSeedSameDelaySequence) {
  DelayModelConfig u;
  u.kind = DelayModelConfig::Kind::kUniform;
  u.uniform_lo_s = 0.005;
  u.uniform_hi_s = 0.05;
  u.seed = 77;
  ShimOptions o = options(u);
  const RunResult a = run_through_shim(o, 7, "seed_a", 500);
  const RunResult b = run_through_shim(o, 8, "seed_b", 500);
  auto delays = [](const RunResult& r) {
    std::map<std::uint64_t, std::int64_t> d;
    for (const GroundTruth& g : r.truth) {
      if (g.drop == DropReason::kNone && !g.duplicate) d[g.index] = g.due_ns - g.arrival_ns;
    }
    return d;
  };
  const auto da = delays(a), db = delays(b);
  ASSERT_GE(da.size(), 500u);
  size_t same = 0;
  for (const auto& [index, d] : da) {
    auto it = db.find(index);
    if (it != db.end() && std::llabs(it->second - d) <= 1) ++same;
  }
  EXPECT_EQ(same, std::min(da.size(), db.size()));
  // And it is the model's own sequence.
  Link link(o.link);
  for (const auto& [index, d] : da) {
    EXPECT_NEAR(static_cast<double>(d) * 1e-9, link.delay_s(index, 0.0), 1e-9);
  }
}

TEST(ShimConfig, BadModelsAreRejectedAtConfigurationTime) {
  ShimOptions o = options(constant(-0.1));
  o.link.loss.kind = LossKind::kBernoulli;
  o.link.loss.probability = 1.5;
  try {
    Shim shim(o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("link.delay.constant_s = -0.1"), std::string::npos) << w;
    EXPECT_NE(w.find("link.loss.probability = 1.5"), std::string::npos) << w;
  }
}

}  // namespace
}  // namespace teleop::netem

#include "teleop/config/scenario.hpp"
#include "teleop/sim/sim.hpp"

namespace teleop::netem {
namespace {

TEST(ShimVsSim, SameSeedSamePerPacketFatesInTeleopSimAndOnTheWire) {
  // One scenario: the paper's forward jitter with its noise drawn per packet (hold_s 0: the
  // delay then depends on the send time only through the smooth sinusoid, so the wire's pacing
  // jitter cannot move a packet into another noise window), independent reordering, 10 %
  // Bernoulli loss, 2 % duplicates, packet channel, 3 s. teleop-sim writes each packet's fate; the
  // shim, configured from the same file, decides for the real datagrams.
  const std::string text = R"(
dof: 2
simulation { duration_s: 3 }
master { plant { mass_kg: [1.2, 1.1] length_m: [1, 2] } nominal { mass_kg: [1, 1] length_m: [1, 2] } q0_rad: [0.5, 0.5] }
slave  { plant { mass_kg: [1.3, 1.2] length_m: [1, 2] } nominal { mass_kg: [1, 1] length_m: [1, 2] } q0_rad: [0, 0] }
network {
  channel: PACKET
  forward { paper_jitter { hold_s: 0 } seed: 11 loss { bernoulli: 0.1 } duplicate_probability: 0.02 }
}
)";
  const config::Scenario sc = config::parse_scenario(text, "packet-test");
  sim::SimOptions so;
  so.out_dir =
      (std::filesystem::temp_directory_path() / ("teleop-packets-" + std::to_string(getpid())))
          .string();
  sim::run(sc, so);
  const std::vector<TraceRow> sim_rows = load_trace(so.out_dir + "/packets_forward.csv");
  std::filesystem::remove_all(so.out_dir);
  ASSERT_EQ(sim_rows.size(), 3000u);

  ShimOptions o;
  o.link = sc.network.forward.link;
  o.interfaces = {"127.0.0.1"};
  const RunResult r = run_through_shim(o, 9, "vs_sim", 3000);
  std::map<std::uint64_t, const GroundTruth*> wire;
  for (const GroundTruth& g : r.truth) {
    if (!g.duplicate) wire[g.index] = &g;
  }
  ASSERT_EQ(wire.size(), 3000u);
  // Delay = deterministic part (the sinusoid of the send time) + noise (drawn per packet index).
  // The noise must be the very same draw on both sides; the sinusoid differs only by the wire's
  // pacing error (slope at most 0.6 s/s), which a loaded machine can make a few ms.
  const DelayModel model(sc.network.forward.link.delay);
  size_t same_fate = 0, same_noise = 0, close_delay = 0, delivered = 0, clamped = 0;
  for (size_t k = 0; k < sim_rows.size(); ++k) {
    const GroundTruth& g = *wire.at(k);
    const bool wire_drop = g.drop != DropReason::kNone;
    if (wire_drop == sim_rows[k].drop) ++same_fate;
    if (wire_drop || sim_rows[k].drop) continue;
    ++delivered;
    const double d_wire = static_cast<double>(g.due_ns - g.arrival_ns) * 1e-9;
    const double d_sim = sim_rows[k].delay_s;
    const double t_wire = static_cast<double>(g.arrival_ns) * 1e-9;
    const double t_sim = static_cast<double>(k) * sc.simulation.step_s;
    const auto& cfg = sc.network.forward.link.delay;
    if (d_wire <= cfg.min_s + 1e-9 || d_wire >= cfg.max_s - 1e-9 || d_sim <= cfg.min_s + 1e-9 ||
        d_sim >= cfg.max_s - 1e-9) {
      ++clamped;  // the clamp hides the noise
      continue;
    }
    const double noise_wire = d_wire - model.deterministic_s(t_wire);
    const double noise_sim = d_sim - model.deterministic_s(t_sim);
    if (std::abs(noise_wire - noise_sim) <= 2e-9) ++same_noise;  // ns rounding of due times
    if (std::abs(d_wire - d_sim) <= 1e-3) ++close_delay;
  }
  EXPECT_EQ(same_fate, 3000u);  // loss is decided per datagram index: identical
  EXPECT_EQ(same_noise, delivered - clamped);
  EXPECT_GE(static_cast<double>(close_delay), 0.95 * static_cast<double>(delivered - clamped));
  EXPECT_NEAR(static_cast<double>(r.stats.dropped), 300.0, 60.0);
  std::printf(
      "sim vs wire: %zu of 3000 fates equal, %zu of %zu noise draws equal (%zu clamped), "
      "%zu delays within 1 ms\n",
      same_fate, same_noise, delivered - clamped, clamped, close_delay);
}

TEST(Shim, ScopeAllDelaysDiscoveryToo) {
  ShimOptions o = options(constant(0.25));
  o.scope = Scope::kAll;
  Shim shim(o);
  DdsPair pair(domain_for(10), topic_name("scope"), &shim);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(pair.wait_matched(std::chrono::seconds(20)));
  const double match_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const ShimStats s = shim.stats();
  EXPECT_EQ(s.passed_through, 0u);  // nothing bypasses the delay
  EXPECT_GT(s.user_datagrams, 0u);  // discovery datagrams went through the model
  EXPECT_GE(match_s, 0.25);         // the receiver heard the sender 0.25 s late at least
}

// EpochMode::kExplicit (what the sides use): until set_epoch() nothing is delayed, so the session
// handshake is not part of the run's link model; from set_epoch() on the model applies as always.
TEST(Shim, ExplicitEpochDelaysNothingBeforeItIsSet) {
  ShimOptions o = options(constant(0.3));
  o.epoch_mode = EpochMode::kExplicit;
  Shim shim(o);
  DdsPair pair(domain_for(11), topic_name("epoch"), &shim);
  ASSERT_TRUE(pair.wait_matched(std::chrono::seconds(10)));
  constexpr std::uint64_t kEach = 300;
  pair.publish_paced(kEach, kPeriod);
  // Explicit waits for 95 % (a BEST_EFFORT reader may lose one on a loaded machine).
  constexpr std::size_t kEnough = kEach * 95 / 100;
  ASSERT_TRUE(pair.wait_received(std::chrono::seconds(3), [](size_t n) { return n >= kEnough; }));
  const ShimStats before = shim.stats();
  EXPECT_EQ(before.user_datagrams, 0u) << "no datagram went through the model before the epoch";
  EXPECT_GE(before.passed_through, kEach);
  shim.set_epoch(std::chrono::steady_clock::now());
  pair.publish_paced(kEach, kPeriod);
  const std::size_t first = pair.received().size();
  ASSERT_TRUE(pair.wait_received(std::chrono::seconds(5),
                                 [&](size_t n) { return n >= first + kEnough; }));
  std::vector<double> early_ms, late_ms;
  for (const Received& r : pair.received())  // RTPS sequence numbers count from 1
    (r.writer_sn <= kEach ? early_ms : late_ms)
        .push_back(static_cast<double>(r.t_recv_ns - r.t_send_ns) * 1e-6);
  EXPECT_LE(percentile(early_ms, 0.5), 50.0) << "delayed before the epoch";
  EXPECT_NEAR(percentile(late_ms, 0.5), 300.0, 2.0) << "not delayed after it";
  EXPECT_GE(shim.stats().user_datagrams, kEach);
  std::printf("explicit epoch: before it p50 %.2f ms (n = %zu), after it p50 %.2f ms (n = %zu)\n",
              percentile(early_ms, 0.5), early_ms.size(), percentile(late_ms, 0.5),
              late_ms.size());
}

}  // namespace
}  // namespace teleop::netem

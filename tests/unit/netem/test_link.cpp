// Unit tests of the link model: loss statistics, fifo/independent ordering, duplication, outage,
// regimes, trace replay and files, validation, reproducibility and no allocation in decide().
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "teleop/netem/link.hpp"

// Allocations are counted by tests/support/alloc_counter.cpp (linked into this binary).

namespace teleop::netem {
namespace {

using Kind = DelayModelConfig::Kind;

// z of the two-sided 99.9 % normal interval.
constexpr double kZ999 = 3.2905267314919;

// True when `count` successes in n trials lie inside the 99.9 % (normal approximation) binomial
// interval of probability p.
::testing::AssertionResult inside_binomial_999(std::size_t count, std::size_t n, double p) {
  const double mean = static_cast<double>(n) * p;
  const double half = kZ999 * std::sqrt(static_cast<double>(n) * p * (1.0 - p));
  const double c = static_cast<double>(count);
  if (c >= mean - half && c <= mean + half) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << count << " of " << n << " outside [" << mean - half
                                       << ", " << mean + half << "] for p = " << p;
}

DelayModelConfig constant(double delay_s) {
  DelayModelConfig c;
  c.kind = Kind::kConstant;
  c.constant_s = delay_s;
  return c;
}

LinkConfig constant_link(double delay_s) {
  LinkConfig c;
  c.delay = constant(delay_s);
  return c;
}

// Times i / 1024 s: exactly representable, so window boundaries are exact.
double dyadic_t(std::size_t i) { return static_cast<double>(i) / 1024.0; }

std::vector<Decision> run(Link& link, std::size_t n, double rate_hz) {
  std::vector<Decision> out(n);
  for (std::size_t i = 0; i < n; ++i) link.decide(i, static_cast<double>(i) / rate_hz, out[i]);
  return out;
}

std::size_t count_drops(const std::vector<Decision>& d, DropReason reason) {
  std::size_t n = 0;
  for (const Decision& x : d) n += x.drop == reason ? 1 : 0;
  return n;
}

bool same(const Decision& a, const Decision& b) {
  return a.drop == b.drop && a.due_s == b.due_s && a.delay_s == b.delay_s &&
         a.duplicate == b.duplicate;
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "test_link_" + name;
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}

// The message of the ConfigError that `f` throws ("" and a test failure when it does not).
template <typename F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError";
  return "";
}

// --- loss ------------------------------------------------------------------------------------

TEST(LinkLoss, BernoulliTwentyPercentInsideBinomialInterval) {
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kBernoulli;
  c.loss.probability = 0.2;
  c.seed = 7;
  Link link(c);
  const std::size_t n = 100000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  EXPECT_TRUE(inside_binomial_999(count_drops(d, DropReason::kLoss), n, 0.2));
  EXPECT_EQ(count_drops(d, DropReason::kLoss) + count_drops(d, DropReason::kNone), n);
}

TEST(LinkLoss, ProbabilityZeroNeverDropsAndOneAlwaysDrops) {
  for (double p : {0.0, 1.0}) {
    LinkConfig c = constant_link(0.01);
    c.loss.kind = LossKind::kBernoulli;
    c.loss.probability = p;
    Link link(c);
    const std::size_t n = 50000;
    const std::vector<Decision> d = run(link, n, 1000.0);
    EXPECT_EQ(count_drops(d, DropReason::kLoss), p == 0.0 ? 0u : n) << "p = " << p;
  }
  // The same limits in the Gilbert-Elliott form: loss 0 in both states, then 1 in both.
  for (double p : {0.0, 1.0}) {
    LinkConfig c = constant_link(0.01);
    c.loss.kind = LossKind::kGilbertElliott;
    c.loss.p_good_to_bad = 0.3;
    c.loss.p_bad_to_good = 0.3;
    c.loss.loss_good = p;
    c.loss.loss_bad = p;
    Link link(c);
    const std::size_t n = 50000;
    EXPECT_EQ(count_drops(run(link, n, 1000.0), DropReason::kLoss), p == 0.0 ? 0u : n);
  }
}

TEST(LinkLoss, GilbertElliottMatchesStationaryLossRate) {
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.05;
  c.loss.p_bad_to_good = 0.3;
  c.loss.loss_good = 0.01;
  c.loss.loss_bad = 0.8;
  c.seed = 11;
  Link link(c);
  const std::size_t n = 400000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  const double pi_bad = 0.05 / (0.05 + 0.3);
  const double expected = (1.0 - pi_bad) * 0.01 + pi_bad * 0.8;  // 0.1229
  const double rate = static_cast<double>(count_drops(d, DropReason::kLoss)) / n;
  // The state is correlated over ~1 / (p_gb + p_bg) datagrams; the standard error is ~0.0012.
  EXPECT_NEAR(rate, expected, 0.006);
}

TEST(LinkLoss, GilbertElliottBurstsHaveMeanLengthOneOverPBadToGood) {
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.02;
  c.loss.p_bad_to_good = 0.25;
  c.loss.loss_good = 0.0;
  c.loss.loss_bad = 1.0;
  c.seed = 3;
  Link link(c);
  const std::size_t n = 400000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  std::size_t bursts = 0;
  std::size_t lost = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (d[i].drop != DropReason::kLoss) continue;
    ++lost;
    if (i == 0 || d[i - 1].drop != DropReason::kLoss) ++bursts;
  }
  ASSERT_GT(bursts, 1000u);
  const double mean_burst = static_cast<double>(lost) / static_cast<double>(bursts);
  // Geometric with mean 4 and variance 12; ~7000 bursts give a standard error of ~0.04.
  EXPECT_NEAR(mean_burst, 1.0 / 0.25, 0.25);
  EXPECT_NEAR(static_cast<double>(lost) / n, 0.02 / (0.02 + 0.25), 0.01);
}

TEST(LinkLoss, GilbertElliottPairsMatchTheChainWithIndependentDraws) {
  // P(datagrams n and n+1 both lost) from the chain, with the loss draw and the transition draw
  // independent: good (pi 2/3) loses half and moves to bad half the time, bad (pi 1/3) always
  // loses and always returns: 2/3 * 1/2 * (1/2 * 1/2 + 1/2 * 1) + 1/3 * 1 * 1/2 = 5/12. Had one
  // draw decided both, a loss in good would always be followed by bad, giving 1/2.
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.5;
  c.loss.p_bad_to_good = 1.0;
  c.loss.loss_good = 0.5;
  c.loss.loss_bad = 1.0;
  c.seed = 17;
  Link link(c);
  const std::size_t n = 200000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    pairs += d[i].drop == DropReason::kLoss && d[i + 1].drop == DropReason::kLoss ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(pairs) / static_cast<double>(n - 1), 5.0 / 12.0, 0.01);
  EXPECT_NEAR(static_cast<double>(count_drops(d, DropReason::kLoss)) / static_cast<double>(n),
              2.0 / 3.0, 0.01);
}

TEST(LinkLoss, GilbertElliottChainAdvancesThroughOutageDrops) {
  // The decisions after an outage equal those of a link without the outage: the chain moved on
  // during the outage exactly as if the datagrams had been judged by the loss model.
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.1;
  c.loss.p_bad_to_good = 0.2;
  LinkConfig with_outage = c;
  with_outage.outage.start_s = 1.0;
  with_outage.outage.duration_s = 1.0;
  Link a(c);
  Link b(with_outage);
  const std::vector<Decision> da = run(a, 3000, 1000.0);
  const std::vector<Decision> db = run(b, 3000, 1000.0);
  for (std::size_t i = 2000; i < 3000; ++i) ASSERT_TRUE(same(da[i], db[i])) << "datagram " << i;
}

// --- ordering --------------------------------------------------------------------------------

LinkConfig paper_link(ReorderMode mode) {
  LinkConfig c;
  c.delay = DelayModelConfig::paper_forward();
  c.reorder = mode;
  return c;
}

TEST(LinkOrder, FifoNeverGivesAnEarlierDueTime) {
  Link link(paper_link(ReorderMode::kFifo));
  Link model(paper_link(ReorderMode::kIndependent));
  const std::size_t n = 10000;  // 10 s at 1 kHz
  const std::vector<Decision> d = run(link, n, 1000.0);
  std::size_t held = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 1000.0;
    ASSERT_EQ(d[i].drop, DropReason::kNone);
    if (i > 0) {
      ASSERT_GE(d[i].due_s, d[i - 1].due_s) << "datagram " << i;
    }
    // Never earlier than the model's own due time; exactly it unless held behind the previous.
    const double own = t + model.delay_s(i, t);
    ASSERT_GE(d[i].due_s, own);
    if (d[i].due_s > own) {
      ++held;
      ASSERT_EQ(d[i].due_s, d[i - 1].due_s);
    }
    EXPECT_EQ(d[i].delay_s, d[i].due_s - t);
  }
  EXPECT_GT(held, 0u);  // the clamp really acted
}

TEST(LinkOrder, IndependentReordersWithTheSameInput) {
  Link link(paper_link(ReorderMode::kIndependent));
  const std::size_t n = 10000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  std::size_t inversions = 0;
  for (std::size_t i = 1; i < n; ++i) inversions += d[i].due_s < d[i - 1].due_s ? 1 : 0;
  EXPECT_GT(inversions, 10u);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 1000.0;
    ASSERT_EQ(d[i].due_s, t + link.delay_s(i, t));  // each its own due time
  }
}

// --- duplication and outage -------------------------------------------------------------------

TEST(LinkDuplicate, RateInsideBinomialIntervalAndLimits) {
  LinkConfig c = constant_link(0.02);
  c.duplicate_probability = 0.1;
  c.seed = 5;
  Link link(c);
  const std::size_t n = 100000;
  const std::vector<Decision> d = run(link, n, 1000.0);
  std::size_t dups = 0;
  for (const Decision& x : d) dups += x.duplicate ? 1 : 0;
  EXPECT_TRUE(inside_binomial_999(dups, n, 0.1));

  c.duplicate_probability = 1.0;
  Link all(c);
  for (const Decision& x : run(all, 1000, 1000.0)) ASSERT_TRUE(x.duplicate);
  c.duplicate_probability = 0.0;
  Link none(c);
  for (const Decision& x : run(none, 1000, 1000.0)) ASSERT_FALSE(x.duplicate);
}

TEST(LinkDuplicate, DroppedDatagramsAreNotDuplicated) {
  LinkConfig c = constant_link(0.02);
  c.duplicate_probability = 1.0;
  c.loss.kind = LossKind::kBernoulli;
  c.loss.probability = 0.5;
  Link link(c);
  for (const Decision& x : run(link, 10000, 1000.0)) {
    ASSERT_EQ(x.duplicate, x.drop == DropReason::kNone);
  }
}

TEST(LinkOutage, DropsExactlyTheWindow) {
  LinkConfig c = constant_link(0.05);
  c.outage.start_s = 2.0;
  c.outage.duration_s = 0.5;
  Link link(c);
  const std::size_t n = 5 * 1024;
  for (std::size_t i = 0; i < n; ++i) {
    Decision d;
    link.decide(i, dyadic_t(i), d);
    const bool inside = i >= 2048 && i < 2560;  // [2.0, 2.5) s at 1024 Hz
    ASSERT_EQ(d.drop, inside ? DropReason::kOutage : DropReason::kNone) << "t = " << dyadic_t(i);
    if (inside) {
      ASSERT_EQ(d.due_s, dyadic_t(i));
      ASSERT_EQ(d.delay_s, 0.0);
    } else {
      ASSERT_NEAR(d.delay_s, 0.05, 1e-12);
    }
  }
}

TEST(LinkOutage, ZeroDurationIsNoOutage) {
  LinkConfig c = constant_link(0.05);
  c.outage.start_s = 0.0;
  c.outage.duration_s = 0.0;
  Link link(c);
  EXPECT_EQ(count_drops(run(link, 2000, 1000.0), DropReason::kNone), 2000u);
}

// --- reproducibility --------------------------------------------------------------------------

LinkConfig busy_link(std::uint64_t seed) {
  LinkConfig c;
  DelayModelConfig u;
  u.kind = Kind::kUniform;
  u.uniform_lo_s = 0.01;
  u.uniform_hi_s = 0.2;
  c.regimes = {RegimeConfig{DelayModelConfig::paper_forward(), 0.5}, RegimeConfig{u, 0.3}};
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.05;
  c.loss.p_bad_to_good = 0.4;
  c.loss.loss_good = 0.02;
  c.loss.loss_bad = 0.7;
  c.duplicate_probability = 0.05;
  c.outage.start_s = 1.0;
  c.outage.duration_s = 0.2;
  c.seed = seed;
  return c;
}

TEST(LinkReproducibility, SameSeedSameSequenceDifferentSeedsDiffer) {
  Link a(busy_link(42));
  Link b(busy_link(42));
  Link other(busy_link(43));
  const std::size_t n = 5000;
  const std::vector<Decision> da = run(a, n, 1000.0);
  const std::vector<Decision> db = run(b, n, 1000.0);
  const std::vector<Decision> dc = run(other, n, 1000.0);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(same(da[i], db[i])) << "datagram " << i;
    differ += same(da[i], dc[i]) ? 0 : 1;
  }
  EXPECT_GT(differ, n / 10);

  // reset() replays the sequence from the start.
  a.reset();
  const std::vector<Decision> again = run(a, n, 1000.0);
  for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(same(da[i], again[i])) << "datagram " << i;
}

TEST(LinkReproducibility, StreamsAreDistinct) {
  // Loss and duplication from one seed are not the same draws: with equal probabilities the two
  // patterns must disagree often.
  LinkConfig c = constant_link(0.01);
  c.loss.kind = LossKind::kBernoulli;
  c.loss.probability = 0.5;
  c.duplicate_probability = 0.5;
  LinkConfig no_loss = c;
  no_loss.loss.kind = LossKind::kNone;
  Link lossy(c);
  Link dup(no_loss);
  std::size_t agree = 0;
  const std::size_t n = 20000;
  for (std::size_t i = 0; i < n; ++i) {
    Decision a;
    Decision b;
    const double t = static_cast<double>(i) / 1000.0;
    lossy.decide(i, t, a);
    dup.decide(i, t, b);
    agree += (a.drop == DropReason::kLoss) == b.duplicate ? 1 : 0;
  }
  EXPECT_TRUE(inside_binomial_999(agree, n, 0.5));
}

// --- regimes ---------------------------------------------------------------------------------

LinkConfig two_regimes(std::uint64_t seed) {
  LinkConfig c;
  c.regimes = {RegimeConfig{constant(0.05), 1.0}, RegimeConfig{constant(0.5), 1.0}};
  c.seed = seed;
  return c;
}

TEST(LinkRegimes, TwoRegimesShareTimeEvenly) {
  Link link(two_regimes(9));
  const std::size_t n = 2000000;  // 2000 s every 1 ms
  std::size_t in_first = 0;
  std::size_t switches = 0;
  int previous = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int r = link.regime_at(static_cast<double>(i) / 1000.0);
    ASSERT_TRUE(r == 0 || r == 1);
    in_first += r == 0 ? 1 : 0;
    switches += r != previous ? 1 : 0;
    previous = r;
  }
  EXPECT_EQ(link.regime_at(0.0), 0);  // starts in regime 0
  // ~2000 dwells of mean 1 s: the fraction has a standard error of ~0.011.
  EXPECT_NEAR(static_cast<double>(in_first) / n, 0.5, 0.05);
  // ~2000 switches, standard deviation ~45.
  EXPECT_NEAR(static_cast<double>(switches), 2000.0, 250.0);
}

TEST(LinkRegimes, DwellTimesFollowEachRegimesMean) {
  // Mean dwells 0.5 s and 1.5 s alternate, so regime 1 holds 1.5 / (0.5 + 1.5) = 3/4 of the time.
  LinkConfig c = two_regimes(13);
  c.regimes[0].mean_dwell_s = 0.5;
  c.regimes[1].mean_dwell_s = 1.5;
  Link link(c);
  const std::size_t n = 4000000;  // 4000 s every 1 ms: ~2000 cycles
  std::size_t in_second = 0;
  for (std::size_t i = 0; i < n; ++i) {
    in_second += link.regime_at(static_cast<double>(i) / 1000.0) == 1 ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(in_second) / static_cast<double>(n), 0.75, 0.03);
}

TEST(LinkRegimes, DelayFollowsTheRegime) {
  Link link(two_regimes(9));
  std::size_t slow = 0;
  for (std::size_t i = 0; i < 20000; ++i) {
    const double t = static_cast<double>(i) / 1000.0;
    Decision d;
    link.decide(i, t, d);
    const int r = link.regime_at(t);
    ASSERT_NEAR(d.delay_s, r == 0 ? 0.05 : 0.5, 1e-12) << "t = " << t;
    ASSERT_EQ(link.delay_s(i, t), r == 0 ? 0.05 : 0.5);
    slow += r == 1 ? 1 : 0;
  }
  EXPECT_GT(slow, 0u);
}

TEST(LinkRegimes, ScheduleDoesNotDependOnQueryRate) {
  Link fine(two_regimes(21));
  Link coarse(two_regimes(21));
  Link deciding(two_regimes(21));
  Link fresh(two_regimes(21));
  std::size_t checked = 0;
  for (std::size_t i = 0; i < 200000; ++i) {  // 200 s every 1 ms
    const double t = static_cast<double>(i) / 1000.0;
    const int r_fine = fine.regime_at(t);
    Decision d;
    deciding.decide(i, t, d);
    if (i % 7 == 0) {  // the common times with sampling every 7 ms
      ASSERT_EQ(coarse.regime_at(t), r_fine) << "t = " << t;
      ASSERT_EQ(deciding.regime_at(t), r_fine) << "t = " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 28000u);
  // Out-of-order queries replay the schedule: the answer is still the same function of time.
  for (double t : {150.0, 3.0, 199.0, 0.5, 77.7}) {
    EXPECT_EQ(fresh.regime_at(t), fine.regime_at(t)) << "t = " << t;
  }
}

TEST(LinkRegimes, SwitchGoesUniformlyToAnotherRegime) {
  LinkConfig c;
  c.regimes = {RegimeConfig{constant(0.01), 1.0}, RegimeConfig{constant(0.02), 1.0},
               RegimeConfig{constant(0.03), 1.0}};
  c.seed = 4;
  Link link(c);
  std::size_t transitions[3][3] = {};
  int previous = link.regime_at(0.0);
  EXPECT_EQ(previous, 0);
  for (std::size_t i = 1; i < 3000000; ++i) {  // 3000 s every 1 ms
    const int r = link.regime_at(static_cast<double>(i) / 1000.0);
    if (r != previous) ++transitions[previous][r];
    previous = r;
  }
  for (int from = 0; from < 3; ++from) {
    const std::size_t a = transitions[from][(from + 1) % 3];
    const std::size_t b = transitions[from][(from + 2) % 3];
    ASSERT_GT(a + b, 500u);
    EXPECT_TRUE(inside_binomial_999(a, a + b, 0.5)) << "from regime " << from;
  }
}

TEST(LinkRegimes, OneRegimeNeverSwitches) {
  LinkConfig c;
  c.regimes = {RegimeConfig{constant(0.07), 0.001}};
  Link link(c);
  for (std::size_t i = 0; i < 10000; ++i) ASSERT_EQ(link.regime_at(static_cast<double>(i)), 0);
  EXPECT_EQ(link.delay_s(0, 5000.0), 0.07);
}

// --- trace -----------------------------------------------------------------------------------

LinkConfig trace_link() {
  LinkConfig c;
  c.trace = {TraceRow{1.0, 0.1, false}, TraceRow{2.0, 0.0, true}, TraceRow{3.0, 0.3, false},
             TraceRow{3.0, 0.35, false}};
  return c;
}

TEST(LinkTrace, StepFunctionDropRowsAndBeforeFirstRow) {
  Link link(trace_link());
  struct Case {
    double t_s;
    DropReason drop;
    double delay_s;
  };
  const Case cases[] = {
      {0.0, DropReason::kNone, 0.1},  // before the first row: the first row
      {0.5, DropReason::kNone, 0.1},    {1.0, DropReason::kNone, 0.1},
      {1.999, DropReason::kNone, 0.1},  {2.0, DropReason::kTrace, 0.0},
      {2.5, DropReason::kTrace, 0.0},   {3.0, DropReason::kNone, 0.35},  // last of equal times
      {100.0, DropReason::kNone, 0.35},
  };
  std::uint64_t index = 0;
  for (const Case& k : cases) {
    Decision d;
    link.decide(index++, k.t_s, d);
    EXPECT_EQ(d.drop, k.drop) << "t = " << k.t_s;
    EXPECT_NEAR(d.delay_s, k.delay_s, 1e-12) << "t = " << k.t_s;
    if (k.drop == DropReason::kNone) {
      EXPECT_EQ(link.delay_s(index, k.t_s), k.delay_s);
    } else {
      EXPECT_TRUE(std::isnan(link.delay_s(index, k.t_s)));
    }
  }
}

TEST(LinkTrace, SaveLoadRoundTripIsExact) {
  const std::vector<TraceRow> rows = {
      {0.0, 0.1, false},
      {0.001, 1.0 / 3.0, false},
      {0.002, 0.0, true},
      {0.002, 1e-9, false},
      {12.345678901234567, 0.4567890123456789, false},
      {100.0, 0.0, true},
  };
  const std::string path = temp_path("roundtrip.csv");
  save_trace(path, rows);
  const std::vector<TraceRow> back = load_trace(path);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].t_send_s, rows[i].t_send_s) << "row " << i;
    EXPECT_EQ(back[i].drop, rows[i].drop) << "row " << i;
    if (!rows[i].drop) {
      EXPECT_EQ(back[i].delay_s, rows[i].delay_s) << "row " << i;
    }
  }
  // A loaded trace drives a link.
  LinkConfig c;
  c.trace = back;
  c.trace_source = path;
  Link link(c);
  Decision d;
  link.decide(0, 0.0025, d);
  EXPECT_EQ(d.drop, DropReason::kNone);
  EXPECT_NEAR(d.delay_s, 1e-9, 1e-15);
  std::remove(path.c_str());
}

TEST(LinkTrace, LoadSkipsCommentsBlankLinesAndHeader) {
  const std::string path = temp_path("comments.csv");
  write_file(path,
             "# recorded run\n\n t_send_s , delay_s \r\n0.0,0.2\n  # another\n0.5 , drop\r\n"
             "1.0,0.25\n");
  const std::vector<TraceRow> rows = load_trace(path);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].delay_s, 0.2);
  EXPECT_TRUE(rows[1].drop);
  EXPECT_EQ(rows[1].t_send_s, 0.5);
  EXPECT_EQ(rows[2].t_send_s, 1.0);
  EXPECT_EQ(rows[2].delay_s, 0.25);
  std::remove(path.c_str());
}

TEST(LinkTrace, MalformedLinesNameFileAndLine) {
  const std::string path = temp_path("bad.csv");
  struct Case {
    std::string text;
    std::string expected;  // after "<path>:"
  };
  const std::string head = "t_send_s,delay_s\n# c\n0.0,0.1\n\n0.1,drop\n0.2,0.1\n";  // lines 1-6
  const std::vector<Case> cases = {
      {head + "x,y\n", "7: expected t_send_s,delay_s or t_send_s,drop, got 'x,y'"},
      {head + "0.3\n", "7: expected t_send_s,delay_s or t_send_s,drop, got '0.3'"},
      {head + "0.3,0.1,0.2\n", "7: expected t_send_s,delay_s or t_send_s,drop, got '0.3,0.1,0.2'"},
      {head + "0.3,\n", "7: expected t_send_s,delay_s or t_send_s,drop, got '0.3,'"},
      {head + "0.3,0.1x\n", "7: expected t_send_s,delay_s or t_send_s,drop, got '0.3,0.1x'"},
      {head + "0.1,0.1\n", "7: t_send_s = 0.1: must be >= the previous row's 0.2 (non-decreasing)"},
      {head + "0.3,-0.01\n", "7: delay_s = -0.01: must be >= 0 and finite"},
      {head + "0.3,inf\n", "7: delay_s = inf: must be >= 0 and finite"},
      {head + "nan,0.1\n", "7: t_send_s = nan: must be finite"},
      {head + "t_send_s,delay_s\n",
       "7: expected t_send_s,delay_s or t_send_s,drop, got "
       "'t_send_s,delay_s'"},  // a header only on the first line
      {"# nothing\n\n", " no rows (expected t_send_s,delay_s or t_send_s,drop)"},
  };
  for (const Case& k : cases) {
    write_file(path, k.text);
    EXPECT_EQ(config_error([&] { load_trace(path); }), path + ":" + k.expected);
  }
  std::remove(path.c_str());
}

TEST(LinkTrace, MissingFile) {
  const std::string path = temp_path("does_not_exist.csv");
  std::remove(path.c_str());
  EXPECT_EQ(config_error([&] { load_trace(path); }),
            path + ": cannot open (No such file or directory)");
}

TEST(LinkTrace, SaveRejectsRowsThatCannotBeLoaded) {
  const std::string path = temp_path("rejected.csv");
  std::remove(path.c_str());
  EXPECT_THROW(save_trace(path, {{0.0, -1.0, false}}), std::invalid_argument);
  EXPECT_THROW(save_trace(path, {{1.0, 0.1, false}, {0.5, 0.1, false}}), std::invalid_argument);
  EXPECT_FALSE(std::ifstream(path).good());  // nothing written
  EXPECT_THROW(save_trace(::testing::TempDir() + "no_such_dir/x.csv", {{0.0, 0.1, false}}),
               std::runtime_error);
}

// --- validation ------------------------------------------------------------------------------

std::vector<std::string> problem_paths(const LinkConfig& c) {
  Problems p;
  c.validate(p);
  std::vector<std::string> paths;
  for (const Problem& x : p.list()) paths.push_back(x.path);
  return paths;
}

TEST(LinkValidation, DefaultsAreValid) {
  EXPECT_TRUE(problem_paths(LinkConfig{}).empty());
  EXPECT_TRUE(problem_paths(busy_link(1)).empty());
  EXPECT_TRUE(problem_paths(trace_link()).empty());
}

TEST(LinkValidation, ReportsEveryBadFieldWithItsPath) {
  LinkConfig c;
  c.delay.max_s = -1.0;
  c.loss.kind = LossKind::kBernoulli;
  c.loss.probability = 1.5;
  c.loss.p_good_to_bad = -0.1;
  c.loss.p_bad_to_good = std::nan("");
  c.loss.loss_good = 2.0;
  c.loss.loss_bad = std::numeric_limits<double>::infinity();
  c.duplicate_probability = -0.5;
  c.outage.start_s = -1.0;
  c.outage.duration_s = -2.0;
  c.reorder = static_cast<ReorderMode>(7);
  const std::vector<std::string> expected = {
      "delay.max_s",        "delay.max_s",       "loss.probability", "loss.p_good_to_bad",
      "loss.p_bad_to_good", "loss.loss_good",    "loss.loss_bad",    "duplicate_probability",
      "outage.start_s",     "outage.duration_s", "reorder"};
  EXPECT_EQ(problem_paths(c), expected);

  // The constructor throws one ConfigError listing all of them, with value and range.
  const std::string what = config_error([&] { Link link(c); });
  EXPECT_NE(what.find("link: loss.probability = 1.5: must be a probability in [0, 1]"),
            std::string::npos)
      << what;
  EXPECT_NE(what.find("link: duplicate_probability = -0.5"), std::string::npos) << what;
  EXPECT_NE(what.find("link: outage.duration_s = -2"), std::string::npos) << what;
  EXPECT_NE(what.find("link: delay.max_s = -1"), std::string::npos) << what;
}

TEST(LinkValidation, RegimePaths) {
  LinkConfig c;
  c.delay.max_s = -1.0;  // unused with regimes, so not reported
  DelayModelConfig bad = constant(0.1);
  bad.min_s = -0.5;
  c.regimes = {RegimeConfig{constant(0.1), 1.0}, RegimeConfig{constant(0.2), 0.0},
               RegimeConfig{bad, std::nan("")}};
  const std::vector<std::string> expected = {"regimes[1].mean_dwell_s", "regimes[2].delay.min_s",
                                             "regimes[2].mean_dwell_s"};
  EXPECT_EQ(problem_paths(c), expected);
  EXPECT_THROW(Link{c}, ConfigError);
}

TEST(LinkValidation, TracePathsAndExclusiveSources) {
  LinkConfig c;
  c.trace = {TraceRow{1.0, 0.1, false}, TraceRow{0.5, -0.1, false}, TraceRow{2.0, -5.0, true},
             TraceRow{std::nan(""), 0.1, false}};
  c.trace_source = "run.csv";
  const std::vector<std::string> expected = {"trace[1].t_send_s", "trace[1].delay_s",
                                             "trace[3].t_send_s"};
  EXPECT_EQ(problem_paths(c), expected);
  const std::string what = config_error([&] { Link link(c); });
  EXPECT_NE(what.find("(run.csv)"), std::string::npos) << what;

  LinkConfig both = trace_link();
  both.regimes = {RegimeConfig{constant(0.1), 1.0}};
  EXPECT_EQ(problem_paths(both), std::vector<std::string>{"trace"});
}

TEST(LinkNames, RoundTrip) {
  for (ReorderMode m : {ReorderMode::kFifo, ReorderMode::kIndependent}) {
    EXPECT_EQ(reorder_mode_from_string(to_string(m)), m);
  }
  for (LossKind k : {LossKind::kNone, LossKind::kBernoulli, LossKind::kGilbertElliott}) {
    EXPECT_EQ(loss_kind_from_string(to_string(k)), k);
  }
  EXPECT_FALSE(reorder_mode_from_string("lifo"));
  EXPECT_FALSE(loss_kind_from_string("gilbert"));
  EXPECT_STREQ(to_string(DropReason::kOutage), "outage");
}

// --- real-time safety ------------------------------------------------------------------------

TEST(LinkRealTime, DecideAllocatesNothing) {
  LinkConfig fifo = busy_link(3);
  fifo.reorder = ReorderMode::kFifo;
  LinkConfig bernoulli = paper_link(ReorderMode::kIndependent);
  bernoulli.loss.kind = LossKind::kBernoulli;
  bernoulli.loss.probability = 0.1;
  const LinkConfig configs[] = {busy_link(3), fifo, bernoulli, trace_link()};
  for (const LinkConfig& c : configs) {
    Link link(c);
    Decision d;
    const std::size_t before = teleop::testing::allocation_count();
    for (std::uint64_t i = 0; i < 20000; ++i) {
      const double t = static_cast<double>(i) / 1000.0;
      link.decide(i, t, d);
      link.delay_s(i, t);
      link.regime_at(t);
    }
    link.regime_at(1.0);  // an earlier time replays the schedule, still without allocating
    link.reset();
    link.decide(0, 0.0, d);
    const std::size_t allocations = teleop::testing::allocation_count() - before;
    EXPECT_EQ(allocations, 0u);
  }
  // The counter works: a vector allocates.
  const std::size_t before = teleop::testing::allocation_count();
  std::vector<int> v(10);
  EXPECT_GT(teleop::testing::allocation_count() - before, 0u);
}

}  // namespace
}  // namespace teleop::netem

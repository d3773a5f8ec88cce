// The paper channel: reads the sender's history at t - dT with linear interpolation.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "teleop/sim/paper_channel.hpp"

namespace teleop::sim {
namespace {

TEST(PaperChannel, InterpolatesTheHistoryAtTMinusDelay) {
  Sample<1> init;
  init.q(0) = -7.0;
  PaperChannel<1> ch(0.001, 2.0, init);
  for (long k = 0; k < 1000; ++k) {
    Sample<1> s;
    s.q(0) = 3.0 * static_cast<double>(k) * 0.001;  // q(t) = 3t, linear: interpolation is exact
    s.dq(0) = 3.0;
    ch.push(s);
  }
  // Now at step 1000 (t = 1 s): dT = 0.3004 reads q(0.6996) = 2.0988.
  EXPECT_NEAR(ch.read(1000, 0.3004).q(0), 3.0 * 0.6996, 1e-12);
  EXPECT_NEAR(ch.read(1000, 0.001).q(0), 3.0 * 0.999, 1e-12);
  EXPECT_DOUBLE_EQ(ch.read(1000, 0.3004).dq(0), 3.0);
  // Before the start: the initial sample.
  EXPECT_EQ(ch.read(1000, 1.5).q(0), -7.0);
}

TEST(PaperChannel, NeverReadsTheFuture) {
  Sample<1> init;
  PaperChannel<1> ch(0.001, 2.0, init);
  for (long k = 0; k < 10; ++k) {
    Sample<1> s;
    s.q(0) = static_cast<double>(k);
    ch.push(s);
  }
  // A delay below one step (or rounding at exactly h) gives the newest sample, step 9.
  EXPECT_EQ(ch.read(10, 1e-9).q(0), 9.0);
  EXPECT_EQ(ch.read(10, 0.001).q(0), 9.0);
}

TEST(PaperChannel, KeepsEnoughHistoryForTheLargestDelay) {
  Sample<1> init;
  PaperChannel<1> ch(0.001, 2.0, init);
  for (long k = 0; k < 10000; ++k) {
    Sample<1> s;
    s.q(0) = static_cast<double>(k);
    ch.push(s);
  }
  EXPECT_NEAR(ch.read(10000, 2.0).q(0), 8000.0, 1e-9);
}

TEST(PaperChannel, NothingPushedOrANanDelayGivesTheInitialSample) {
  // At step 0 nothing has been pushed: whatever the delay (NaN, negative), the initial sample,
  // never a slot of the empty ring (it read ring_[-1 % capacity] before).
  Sample<2> init;
  init.q << -7.0, 3.0;
  init.dq << 0.25, -0.5;
  const PaperChannel<2> empty(0.001, 2.0, init);
  for (double d : {std::nan(""), -0.5, 0.0, 0.3}) {
    const Sample<2> s = empty.read(0, d);
    EXPECT_EQ(s.q, init.q) << d;
    EXPECT_EQ(s.dq, init.dq) << d;
    EXPECT_EQ(s.ddq, init.ddq) << d;
  }
  PaperChannel<2> ch(0.001, 2.0, init);
  for (long k = 0; k < 100; ++k) {
    Sample<2> s;
    s.q.setConstant(static_cast<double>(k));
    ch.push(s);
  }
  EXPECT_EQ(ch.read(100, std::nan("")).q, init.q);
  // A negative delay (the future) is still the newest sample, as a delay below one step.
  EXPECT_EQ(ch.read(100, -1.0).q(0), 99.0);
}

// q, dq and ddq of joint j at step k: three different non-linear functions per joint, so a
// mixed-up field, a wrong neighbour or the wrong fraction shows.
Sample<2> nonlinear(long k) {
  const double t = 0.001 * static_cast<double>(k);
  Sample<2> s;
  s.q << std::sin(3.0 * t), std::cos(2.0 * t) + t * t;
  s.dq << 3.0 * std::cos(3.0 * t) + 10.0 * t * t * t, std::exp(t);
  s.ddq << -9.0 * std::sin(3.0 * t) + 50.0 * t * t, 1.0 / (1.0 + t);
  return s;
}

TEST(PaperChannel, InterpolatesQDqAndDdqLinearlyBetweenTheTwoNeighbours) {
  constexpr double h = 0.001;
  PaperChannel<2> ch(h, 2.0, nonlinear(0));
  const long now = 1500;  // t = 1.5 s; samples 0 .. 1499 pushed
  for (long k = 0; k < now; ++k) ch.push(nonlinear(k));
  // Delays between the steps (and one on a step), spread over the history, given as the step
  // m before now and the fraction w past it: t - d = (now - m + w) h, so the expected reading is
  // (1 - w) x(now - m) + w x(now - m + 1), whatever arithmetic the channel uses.
  for (const auto& [m, w] : std::vector<std::pair<long, double>>{{2, 0.7655},
                                                                 {51, 0.3},
                                                                 {301, 0.6},
                                                                 {655, 0.568},
                                                                 {778, 0.9},
                                                                 {1200, 0.0},
                                                                 {1499, 0.17}}) {
    const double d = (static_cast<double>(m) - w) * h;
    const long j = now - m;
    const Sample<2> a = nonlinear(j), b = nonlinear(j + 1);
    const Sample<2> got = ch.read(now, d);
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(got.q(c), (1 - w) * a.q(c) + w * b.q(c), 1e-9) << "q, d = " << d;
      EXPECT_NEAR(got.dq(c), (1 - w) * a.dq(c) + w * b.dq(c), 1e-9) << "dq, d = " << d;
      EXPECT_NEAR(got.ddq(c), (1 - w) * a.ddq(c) + w * b.ddq(c), 1e-9) << "ddq, d = " << d;
    }
    // The check can tell: off a step, the neighbours differ from the interpolation.
    if (w > 0.1 && w < 0.9) {
      EXPECT_GT(std::abs(got.ddq(0) - a.ddq(0)), 1e-7) << d;
      EXPECT_GT(std::abs(got.ddq(0) - b.ddq(0)), 1e-7) << d;
    }
  }
}

}  // namespace
}  // namespace teleop::sim

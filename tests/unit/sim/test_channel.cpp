// The paper channel: reads the sender's history at t - dT with linear interpolation.
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace teleop::sim

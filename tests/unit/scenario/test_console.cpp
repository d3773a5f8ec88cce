// scenario::Coupling, the master's virtual coupling to a console (docs/controller.md#the-
// operator-at-a-console): F_h = s (K_c (q_ref - q_m) - B_c dq_m) by hand, the re-anchoring at
// engage, the fade on stale input, and the emergency stop's latch.
#include <gtest/gtest.h>

#include "teleop/scenario/console.hpp"

namespace teleop::scenario {
namespace {

config::ConsoleConfig cfg() {
  config::ConsoleConfig c;
  c.enabled = true;
  c.stiffness_nm_rad = 30.0;
  c.damping_nms_rad = 3.0;
  c.stale_after_s = 0.1;
  c.ramp_s = 0.05;
  return c;
}

ConsoleInput<2> input(double r0, double r1, bool engaged, bool stop = false, double age = 0.0) {
  ConsoleInput<2> in;
  in.q_ref << r0, r1;
  in.received = true;
  in.engaged = engaged;
  in.stop = stop;
  in.age_s = age;
  return in;
}

TEST(Coupling, WithoutAConsoleNothing) {
  Coupling<2> c;
  EXPECT_FALSE(c.enabled());
  EXPECT_EQ(c.torque(input(1, 1, true), Vec<2>(0, 0), Vec<2>(1, 1)), Vec<2>::Zero());
}

TEST(Coupling, EngageReAnchorsAtTheMastersPoseAndFadesIn) {
  const double h = 0.001;
  Coupling<2> c(cfg(), h, Vec<2>(0.5, 0.5));
  const Vec<2> q(0.2, -0.1), dq(0.4, -0.2);
  // Disengaged: no force, whatever the reference.
  EXPECT_EQ(c.torque(input(1.0, 2.0, false), q, dq), Vec<2>::Zero());
  // First engaged step: q_ref = q (offset q - r) and the fade still 0: no force at all. The
  // next acts with s = h / ramp = 0.02: F = 0.02 (-3 dq).
  EXPECT_EQ(c.torque(input(1.0, 2.0, true), q, dq), Vec<2>::Zero());
  EXPECT_NEAR(c.reference()(0), 0.2, 1e-12);
  EXPECT_NEAR(c.reference()(1), -0.1, 1e-12);
  const Vec<2> f1 = c.torque(input(1.0, 2.0, true), q, dq);
  EXPECT_NEAR(f1(0), 0.02 * (-3.0 * 0.4), 1e-12);
  EXPECT_NEAR(f1(1), 0.02 * (-3.0 * -0.2), 1e-12);
  // The reference moves by 0.1 rad: q_ref = q + 0.1 from then on; after the ramp s = 1.
  for (int k = 0; k < 60; ++k) c.torque(input(1.1, 2.1, true), q, Vec<2>::Zero());
  EXPECT_DOUBLE_EQ(c.scale(), 1.0);
  const Vec<2> f = c.torque(input(1.1, 2.1, true), q, dq);
  EXPECT_NEAR(f(0), 30.0 * 0.1 - 3.0 * 0.4, 1e-9);
  EXPECT_NEAR(f(1), 30.0 * 0.1 - 3.0 * -0.2, 1e-9);
}

TEST(Coupling, StaleInputFadesOutWithinTheRamp) {
  const double h = 0.001;
  Coupling<2> c(cfg(), h, Vec<2>::Zero());
  const Vec<2> q(0, 0), dq(0, 0);
  for (int k = 0; k < 100; ++k) c.torque(input(0, 0, true), q, dq);
  c.torque(input(0.1, 0.1, true), q, dq);
  EXPECT_TRUE(c.active());
  // Older than stale_after_s: no longer active, s falls by h / ramp per step.
  int steps = 0;
  while (c.scale() > 0.0 && steps < 1000) {
    c.torque(input(0.1, 0.1, true, false, 0.1001), q, dq);
    ++steps;
  }
  // The first stale step acts with s = 1, the 50th after it with 0.02, the 51st with 0: 50 ms.
  EXPECT_EQ(steps, 51);
  EXPECT_TRUE(c.stale());
  EXPECT_EQ(c.torque(input(0.1, 0.1, true, false, 0.2), q, dq), Vec<2>::Zero());
  // Fresh again: re-anchored, so no jump although the reference moved meanwhile.
  const Vec<2> f = c.torque(input(0.9, 0.9, true), q, dq);
  EXPECT_EQ(f, Vec<2>::Zero());
  EXPECT_NEAR(c.reference()(0), 0.0, 1e-12);
}

TEST(Coupling, TheStopLatchesUntilReleasedDisengagedAndEngagedAgain) {
  Coupling<2> c(cfg(), 0.001, Vec<2>::Zero());
  const Vec<2> q(0, 0), dq(0, 0);
  c.torque(input(0, 0, true), q, dq);
  c.torque(input(0, 0, true, true), q, dq);
  EXPECT_TRUE(c.stop_latched());
  EXPECT_FALSE(c.active());
  c.torque(input(0, 0, true, false), q, dq);  // released but still engaged: holds
  EXPECT_TRUE(c.stop_latched());
  c.torque(input(0, 0, false, false, 0.2), q, dq);  // a stale input changes nothing
  EXPECT_TRUE(c.stop_latched());
  c.torque(input(0, 0, false, false), q, dq);  // released and disengaged
  EXPECT_TRUE(c.stop_latched());
  c.torque(input(0, 0, true, false), q, dq);  // engaged again: cleared, coupling acts
  EXPECT_FALSE(c.stop_latched());
  EXPECT_TRUE(c.active());
  EXPECT_EQ(c.bits(), kConsoleFresh | kConsoleEngaged | kConsoleActive);
}

TEST(Coupling, TheForceIsSaturatedPerJoint) {
  Coupling<2> c(cfg(), 0.001, Vec<2>::Zero());
  const Vec<2> q(0, 0), dq(0, 0);
  for (int k = 0; k < 100; ++k) c.torque(input(0, 0, true), q, dq);
  // 10 rad away on joint 1 (30 N m/rad: 300 N m) and 0.5 rad on joint 2 (15 N m).
  const Vec<2> f = c.torque(input(10.0, 0.5, true), q, dq);
  EXPECT_DOUBLE_EQ(f(0), 40.0);
  EXPECT_NEAR(f(1), 15.0, 1e-9);
  const Vec<2> g = c.torque(input(-10.0, 0.5, true), q, dq);
  EXPECT_DOUBLE_EQ(g(0), -40.0);
}

}  // namespace
}  // namespace teleop::scenario

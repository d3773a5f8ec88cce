// The operator's path over real DDS participants in one process (docs/design.md#the-operator):
// a ConsoleWriter's inputs reach the master's ConsoleReader, which pins the first console whose
// input is valid, counts another console's as foreign, and counts invalid inputs (wrong dof, not
// finite, beyond the limit, old seq) without letting them through.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "dds_env.hpp"
#include "teleop/transport/console.hpp"
#include "test_env.hpp"

namespace teleop::transport {
namespace {

using namespace std::chrono_literals;

ConsoleOptions options(int domain) {
  ConsoleOptions o;
  o.domain = domain;
  o.peers = {"127.0.0.1"};
  o.interfaces = {"127.0.0.1"};
  return o;
}

// Waits (bounded) until `pred` holds.
template <typename Pred>
bool wait_for(Pred pred, std::chrono::milliseconds timeout = 10s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

// Until the reader has received nothing new for 50 ms (2 s at most): the samples still on their
// way from an earlier publish loop are in.
void settle(const ConsoleReader& r) {
  const auto end = std::chrono::steady_clock::now() + 2s;
  std::uint64_t seen = r.counters().received;
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(50ms);
    const std::uint64_t now = r.counters().received;
    if (now == seen) return;
    seen = now;
  }
}

TEST(Console, TheMasterPinsOneConsoleAndCountsTheRest) {
  testing::disable_intraprocess();
  const int domain = testing::domain_id(0);
  ConsoleReader reader(options(domain), 2);
  ConsoleWriter first(options(domain));
  ASSERT_TRUE(wait_for([&] { return first.matched() == 1; }));
  const double q[2] = {0.25, -0.5};
  // BEST_EFFORT: publish until one is in (the first may go before the reader's side matched).
  ASSERT_TRUE(wait_for([&] {
    first.publish(q, 2, kInputEngaged);
    return reader.counters().accepted > 0;
  }));
  OperatorSample got;
  ASSERT_TRUE(reader.inbox().read(got));
  EXPECT_EQ(got.dof, 2u);
  // The newest: engaged (only a newly pinned console's first input reads as disengaged).
  if (reader.counters().accepted == 1) {
    EXPECT_EQ(got.flags, 0u);
  } else {
    EXPECT_EQ(got.flags, kInputEngaged);
  }
  EXPECT_DOUBLE_EQ(got.q_ref[0], 0.25);
  EXPECT_DOUBLE_EQ(got.q_ref[1], -0.5);
  EXPECT_GT(got.t_recv_mono_ns, 0);
  EXPECT_TRUE(reader.counters().pinned);

  // A second console: matched, its inputs dropped and counted.
  ConsoleWriter second(options(domain));
  ASSERT_TRUE(wait_for([&] { return reader.counters().writers == 2; }));
  settle(reader);
  const std::uint64_t accepted = reader.counters().accepted;
  while (reader.inbox().read(got)) {
  }
  ASSERT_TRUE(wait_for([&] {
    second.publish(q, 2, kInputEngaged);
    return reader.counters().foreign >= 5;
  }));
  EXPECT_EQ(reader.counters().accepted, accepted);
  EXPECT_FALSE(reader.inbox().read(got));
  // Its emergency stop does count: passed on as the pinned console's last input, stopped.
  ASSERT_TRUE(wait_for([&] {
    second.publish(q, 2, kInputEngaged | kInputStop);
    return reader.counters().foreign_stops > 0;
  }));
  ASSERT_TRUE(reader.inbox().read(got));
  EXPECT_EQ(got.flags, kInputStop);
  EXPECT_DOUBLE_EQ(got.q_ref[0], 0.25);
  EXPECT_EQ(reader.counters().accepted, accepted);
  settle(reader);
  while (reader.inbox().read(got)) {
  }

  // The pinned console's bad inputs: counted as invalid, never in the mailbox.
  const double nan_q[2] = {NAN, 0.0}, far[2] = {2e3, 0.0}, three[3] = {0, 0, 0};
  const std::uint64_t invalid = reader.counters().invalid;
  ASSERT_TRUE(wait_for([&] {
    first.publish(nan_q, 2, 0);
    first.publish(far, 2, 0);
    first.publish(three, 3, 0);
    return reader.counters().invalid >= invalid + 3;
  }));
  EXPECT_EQ(reader.counters().accepted, accepted);
  EXPECT_FALSE(reader.inbox().read(got));
}

TEST(Console, WhenThePinnedConsoleGoesTheNextTakesOver) {
  testing::disable_intraprocess();
  const int domain = testing::domain_id(1);
  ConsoleReader reader(options(domain), 2);
  const double q[2] = {0.1, 0.2};
  auto first = std::make_unique<ConsoleWriter>(options(domain));
  ConsoleWriter second(options(domain));
  ASSERT_TRUE(wait_for([&] { return reader.counters().writers == 2; }));
  ASSERT_TRUE(wait_for([&] {
    first->publish(q, 2, 0);
    return reader.counters().accepted > 0;
  }));
  ASSERT_TRUE(wait_for([&] {
    second.publish(q, 2, 0);
    return reader.counters().foreign > 0;
  }));
  first.reset();
  ASSERT_TRUE(wait_for([&] { return reader.counters().writers == 1; }));
  settle(reader);
  const std::uint64_t accepted = reader.counters().accepted;
  ASSERT_TRUE(wait_for([&] {
    second.publish(q, 2, kInputEngaged);
    return reader.counters().accepted > accepted;
  }));
  EXPECT_TRUE(reader.counters().pinned);
  EXPECT_EQ(reader.counters().pins, 2u);
  // The new console's first input read as disengaged (the coupling re-anchors on the next).
  OperatorSample got;
  ASSERT_TRUE(reader.inbox().read(got));
}

// A console that stops sending but stays matched (a pad pulled out) is replaced after 1 s of
// silence by one that sends.
TEST(Console, ASilentPinnedConsoleGivesWayAfterOneSecond) {
  testing::disable_intraprocess();
  const int domain = testing::domain_id(2);
  ConsoleReader reader(options(domain), 2);
  const double q[2] = {0.1, 0.2};
  ConsoleWriter first(options(domain)), second(options(domain));
  ASSERT_TRUE(wait_for([&] { return reader.counters().writers == 2; }));
  ASSERT_TRUE(wait_for([&] {
    first.publish(q, 2, kInputEngaged);
    return reader.counters().accepted > 0;
  }));
  const auto silent_from = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_for(
      [&] {
        second.publish(q, 2, kInputEngaged);
        return reader.counters().pins == 2;
      },
      5s));
  EXPECT_GE(std::chrono::steady_clock::now() - silent_from, 1s);
  EXPECT_GT(reader.counters().foreign, 0u);
}

}  // namespace
}  // namespace teleop::transport

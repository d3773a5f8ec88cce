// The networked side's control tick allocates nothing and takes no lock: SideTick::update, the
// very function the control thread calls each period (the mailbox read, the side's step, the
// queue pushes, the semaphore post), through the safe hold, the return from it, the limits and a
// fault. Allocations are counted at the malloc level (operator new, Eigen and the C library),
// and Eigen's own check (EIGEN_RUNTIME_NO_MALLOC, built into this test's copy of the tick) must
// not fire either.
#include <gtest/gtest.h>
#include <semaphore.h>

#include <cmath>
#include <optional>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/core/spsc_ring.hpp"
#include "teleop/runtime/side_tick.hpp"

namespace teleop::runtime {
namespace {

struct Queues {
  Mailbox<transport::StateSample> inbox;
  Mailbox<transport::OperatorSample> console;
  SpscRing<transport::StateSample> pub_q{64};
  SpscRing<TickRecord> log_q{64};
  sem_t sem;
  Queues() { sem_init(&sem, 0, 0); }
  ~Queues() { sem_destroy(&sem); }
  TickQueues io() { return {&inbox, &pub_q, &sem, &log_q, &console}; }
};

struct Seen {
  int holds = 0, limited = 0, faults = 0, published = 0, nonfinite_published = 0;
  int coupled = 0, stopped = 0;  // steps with the console's coupling acting, its stop latched
};

// 3000 ticks with samples now and then (as the DDS listener writes them), a gap of 0.8 s (a
// hold and a return), DDS's peer-lost verdict once; from `nan_from` on the remote samples carry
// NaN, which makes the controller's torque NaN (the endpoint rejects such samples; the tick must
// survive them anyway).
template <int N>
Seen run_ticks(const char* file, bool master, std::int64_t nan_from = 1 << 30,
               std::optional<config::ControllerKind> law = std::nullopt) {
  config::Scenario sc =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR "/deploy/scenarios/") + file);
  if (law) sc.controller = *law;
  sc.safety.watchdog_age_s = 0.2;  // the gap below (1.0-1.8 s) is a hold and a return
  config::SideConfig& own = master ? sc.master : sc.slave;
  own.limits.torque_nm.assign(N, 5.0);
  own.limits.velocity_rad_s.assign(N, 0.5);
  own.limits.position_min_rad.assign(N, -0.1);
  own.limits.position_max_rad.assign(N, 0.1);
  Queues qs;
  SideTick<N> tick;
  tick.configure(sc, master ? Side::kMaster : Side::kSlave);
  tick.attach(qs.io());
  transport::StateSample remote, popped;
  remote.dof = N;
  TickRecord log_out;
  Seen seen;
  const int eigen_before = testing::eigen_assert_failures.load();
  Eigen::internal::set_is_malloc_allowed(false);
  testing::AllocationScope scope;
  for (std::int64_t k = 0; k < 3000; ++k) {
    const std::int64_t now_ns = k * 1'000'000;
    if (k % 7 == 0 && (k < 1000 || k > 1800)) {
      remote.seq = static_cast<std::uint64_t>(k);
      remote.q[0] = k >= nan_from ? NAN : 0.001 * static_cast<double>(k);
      remote.wave[0] = 0.01 * static_cast<double>(k % 13);
      remote.energy[0] = 1e-4 * static_cast<double>(k);
      remote.t_recv_mono_ns = now_ns;
      remote.delay_est_ns = 50'000'000;
      qs.inbox.write(remote);
    }
    // A console at 100 Hz (read only by a master whose scenario has one): engaged, silent from
    // 0.6 s to 0.8 s (stale), the stop from 2.0 s, released at 2.1 s, engaged again at 2.2 s.
    if (k % 10 == 0 && (k < 600 || k >= 800)) {
      transport::OperatorSample op;
      op.seq = static_cast<std::uint64_t>(k);
      op.dof = N;
      op.q_ref[0] = 0.3 * std::sin(0.002 * static_cast<double>(k));
      const bool stop = k >= 2000 && k < 2100, engaged = k < 2000 || k >= 2200;
      op.flags = (engaged ? transport::kInputEngaged : 0u) | (stop ? transport::kInputStop : 0u);
      op.t_recv_mono_ns = now_ns;
      qs.console.write(op);
    }
    seen.faults += tick.update(k, now_ns - 20'000, now_ns, k == 2500) == TickStatus::kFault;
    seen.holds += tick.last().rec.mode == 1;
    seen.limited |= static_cast<int>(tick.last().rec.limits);
    seen.coupled += (static_cast<int>(tick.last().rec.op_flags) & 16) != 0;
    seen.stopped += (tick.out().flags & transport::kFlagEmergencyStop) != 0;
    while (qs.pub_q.pop(&popped, 1) == 1) {  // the other threads' side: keep the queues free
      ++seen.published;
      for (int j = 0; j < N; ++j)
        seen.nonfinite_published += !std::isfinite(popped.q[j] + popped.dq[j] + popped.tau[j]);
    }
    qs.log_q.pop(&log_out, 1);
    sem_trywait(&qs.sem);
  }
  const std::size_t allocations = scope.count();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocations, 0u) << file << (master ? " master" : " slave");
  EXPECT_EQ(testing::eigen_assert_failures.load() - eigen_before, 0)
      << file << ": an Eigen check failed in the tick (a heap allocation?)";
  EXPECT_TRUE(std::isfinite(tick.out().tau[0]));
  EXPECT_EQ(tick.last().k, 2999);
  EXPECT_EQ(seen.nonfinite_published, 0);
  return seen;
}

template <int N>
void tick_allocates_nothing(const char* file, bool master,
                            std::optional<config::ControllerKind> law = std::nullopt) {
  const Seen seen = run_ticks<N>(file, master, 1 << 30, law);
  EXPECT_GT(seen.holds, 500) << "the gap and the DDS report should have held";
  EXPECT_NE(seen.limited, 0) << "the tight limits should have acted";
  EXPECT_EQ(seen.faults, 0);
  EXPECT_EQ(seen.published, 3000);
}

TEST(SideTickNoAllocation, MasterAndSlaveCase1) {
  tick_allocates_nothing<2>("case1_free_motion.pbtxt", true);
  tick_allocates_nothing<2>("case1_free_motion.pbtxt", false);
}

TEST(SideTickNoAllocation, WithOperatorAndContact) {
  tick_allocates_nothing<2>("case2_human_operator.pbtxt", true);
  tick_allocates_nothing<2>("case3_environment_contact.pbtxt", false);  // passive contact 2-8 s
  tick_allocates_nothing<3>("experiment_3dof.pbtxt", true);
}

// A master reading a console: the coupling, the fade on stale input and the emergency stop run
// in the tick without allocating.
TEST(SideTickNoAllocation, WithAConsole) {
  const Seen seen = run_ticks<2>("drive.pbtxt", true);
  EXPECT_GT(seen.coupled, 1000);
  EXPECT_GT(seen.stopped, 100);
  EXPECT_EQ(seen.faults, 0);
}

TEST(SideTickNoAllocation, EveryLaw) {
  using config::ControllerKind;
  for (const ControllerKind law : {ControllerKind::kFtc, ControllerKind::kPd, ControllerKind::kWave,
                                   ControllerKind::kTdpa}) {
    tick_allocates_nothing<2>("case1_free_motion.pbtxt", true, law);
    tick_allocates_nothing<2>("case1_free_motion.pbtxt", false, law);
    tick_allocates_nothing<3>("experiment_3dof.pbtxt", false, law);
  }
}

// A NaN from the remote side at t = 2.0 s makes the torque NaN: the side faults, holds to the end
// (latched), says so in its status, publishes nothing more, and still allocates nothing.
TEST(SideTickNoAllocation, ANonFiniteTorqueFaultsIntoTheHold) {
  const Seen seen = run_ticks<2>("case1_free_motion.pbtxt", false, 2002);
  EXPECT_EQ(seen.faults, 3000 - 2002);
  EXPECT_EQ(seen.published, 2002) << "nothing more from the fault on";
}

}  // namespace
}  // namespace teleop::runtime

// The networked side's control tick allocates nothing and takes no lock: ControlTick::run, the
// very function the control thread calls each period (the side's step, the mailbox read, the
// queue pushes, the semaphore post, the live figures), through the safe hold, the return from it
// and the limits too.
#include <gtest/gtest.h>
#include <semaphore.h>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/core/spsc_ring.hpp"
#include "teleop/runtime/control_tick.hpp"

namespace teleop::runtime {
namespace {

template <int N>
void step_allocates_nothing(const char* file, bool master) {
  config::Scenario sc =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR "/deploy/scenarios/") + file);
  sc.safety.watchdog_age_s = 0.2;  // the gap below (1.0-1.8 s) is a hold and a return
  config::SideConfig& own = master ? sc.master : sc.slave;
  own.limits.torque_nm.assign(N, 5.0);
  own.limits.velocity_rad_s.assign(N, 0.5);
  own.limits.position_min_rad.assign(N, -0.1);
  own.limits.position_max_rad.assign(N, 0.1);
  SideLoop<N> loop;
  loop.configure(sc, master ? Side::kMaster : Side::kSlave);
  Mailbox<transport::StateSample> inbox;
  SpscRing<transport::StateSample> pub_q(64);
  SpscRing<StepLog> log_q(64);
  sem_t sem;
  sem_init(&sem, 0, 0);
  Live live;
  const TickIo io{&inbox, &pub_q, &sem, &log_q, &live};
  ControlTick<N> tick(loop, io);  // the control thread's own tick
  transport::StateSample remote, popped;
  remote.dof = N;
  StepLog log_out;
  int holds = 0, limited = 0;
  testing::AllocationScope scope;
  for (std::int64_t k = 0; k < 3000; ++k) {
    const std::int64_t now_ns = k * 1'000'000;
    if (k % 7 == 0 && (k < 1000 || k > 1800)) {  // now and then, as the DDS listener writes
      remote.seq = static_cast<std::uint64_t>(k);
      remote.q[0] = 0.001 * static_cast<double>(k);
      remote.t_recv_mono_ns = now_ns;
      remote.delay_est_ns = 50'000'000;
      inbox.write(remote);
    }
    tick.run(k, now_ns - 20'000, now_ns, k == 2500);
    holds += tick.log().mode == control::SafetyMode::kHold;
    limited |= tick.log().limit_flags;
    pub_q.pop(&popped, 1);  // the other threads' side, to keep the queues from filling
    log_q.pop(&log_out, 1);
    sem_trywait(&sem);
  }
  EXPECT_EQ(scope.count(), 0u) << file << (master ? " master" : " slave");
  EXPECT_TRUE(std::isfinite(tick.out().tau[0]));
  EXPECT_EQ(live.k.load(), 2999);
  EXPECT_GE(tick.holds_seen(), 1u);
  EXPECT_GT(holds, 500) << "the gap and the DDS report should have held";
  EXPECT_NE(limited, 0) << "the tight limits should have acted";
  sem_destroy(&sem);
}

TEST(SideLoopNoAllocation, MasterAndSlaveCase1) {
  step_allocates_nothing<2>("case1_free_motion.pbtxt", true);
  step_allocates_nothing<2>("case1_free_motion.pbtxt", false);
}

TEST(SideLoopNoAllocation, WithOperatorAndContact) {
  step_allocates_nothing<2>("case2_human_operator.pbtxt", true);
  step_allocates_nothing<2>("case3_environment_contact.pbtxt", false);  // passive contact 2-8 s
  step_allocates_nothing<3>("experiment_3dof.pbtxt", true);
}

}  // namespace
}  // namespace teleop::runtime

// The networked side's control step allocates nothing and takes no lock: SideLoop::step, the
// mailbox read, the queue pushes and the semaphore post the control thread does each period.
#include <gtest/gtest.h>
#include <semaphore.h>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/netem/spsc_ring.hpp"
#include "teleop/runtime/side_loop.hpp"

namespace teleop::runtime {
namespace {

template <int N>
void step_allocates_nothing(const char* file, bool master) {
  const config::Scenario sc =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR "/deploy/scenarios/") + file);
  SideLoop<N> loop;
  loop.configure(sc, master);
  transport::Mailbox<transport::StateSample> inbox;
  netem::SpscRing<transport::StateSample> pub_q(64);
  netem::SpscRing<StepLog> log_q(64);
  sem_t sem;
  sem_init(&sem, 0, 0);
  transport::StateSample remote, out, popped;
  remote.dof = N;
  StepLog log, log_out;
  testing::AllocationScope scope;
  for (std::int64_t k = 0; k < 3000; ++k) {
    if (k % 7 == 0) {  // a remote sample now and then, as the DDS listener would write it
      remote.seq = static_cast<std::uint64_t>(k);
      remote.q[0] = 0.001 * static_cast<double>(k);
      inbox.write(remote);
    }
    loop.step(k, inbox, out, log);
    if (pub_q.push(out)) sem_post(&sem);
    log_q.push(log);
    pub_q.pop(&popped, 1);  // the other threads' side, to keep the queues from filling
    log_q.pop(&log_out, 1);
    sem_trywait(&sem);
  }
  EXPECT_EQ(scope.count(), 0u) << file << (master ? " master" : " slave");
  EXPECT_TRUE(std::isfinite(out.tau[0]));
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

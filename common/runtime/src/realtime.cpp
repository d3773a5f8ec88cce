// Real-time set-up (see realtime.hpp).
#include "realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>

namespace teleop::runtime {

RealtimeSetup make_realtime(pthread_t thread, int priority) noexcept {
  RealtimeSetup r;
  sched_param sp{};
  sp.sched_priority = priority;
  r.fifo_error = pthread_setschedparam(thread, SCHED_FIFO, &sp);
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) r.mlock_error = errno;
  return r;
}

}  // namespace teleop::runtime

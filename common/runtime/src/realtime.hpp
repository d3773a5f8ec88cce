// Real-time set-up of the control thread (DESIGN.md section 5): SCHED_FIFO and mlockall. A
// failure is the caller's warning to print, never fatal.
#pragma once

#include <pthread.h>

namespace teleop::runtime {

struct RealtimeSetup {
  int fifo_error = 0;   ///< 0: SCHED_FIFO set; else the errno-style code of the failure
  int mlock_error = 0;  ///< 0: memory locked; else errno
};

/// Tries SCHED_FIFO at `priority` for `thread` and mlockall(MCL_CURRENT | MCL_FUTURE).
RealtimeSetup make_realtime(pthread_t thread, int priority = 80) noexcept;

}  // namespace teleop::runtime

#include "voxflow/core/background.hpp"

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace voxflow {

void lowerThisThreadsPriority() {
#ifdef __linux__
  // Linux nice values are per thread: 19 is the lowest priority.
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
#endif
}

}  // namespace voxflow

#pragma once
// Runs work that may crash in a forked child process (docs/design-decisions.md, "Libraries that
// abort run in a child process"): Debian's GDCM keeps its assertions and OpenVDB allocates what a
// damaged file claims. The child's voxflow::Error comes back as one; its abort, fault or
// exhausted memory becomes one error naming the file and the library.
#include <cstdint>
#include <functional>
#include <string>

namespace voxflow {

struct IsolatedOptions {
  std::string library;  // named in the error: "GDCM", "OpenVDB"
  // The child's data (heap and private mappings) may grow by this many bytes beyond what it
  // inherits (RLIMIT_DATA), so a claim beyond the memory budget is a std::bad_alloc there.
  // 0: no limit.
  std::uint64_t dataGrowth = 0;
  // The child's CPU time in seconds (RLIMIT_CPU), so a damaged file that sends a parser into a
  // loop ends as one error instead of a run that never ends. 0: no limit.
  unsigned cpuSeconds = 0;
  // Called in the child before `work` (a library's lock the parent holds, for instance).
  std::function<void()> inChild;
};

// The CPU time a child gets to read `path` (a file, or a folder's files): 30 s, and 1 s more
// for every 4 MB, several times what the parsers need on a slow machine.
// $VOXFLOW_ISOLATED_CPU_SECONDS, when set, replaces it (the fuzz targets set it below their
// own time-out).
unsigned isolatedCpuSeconds(const std::string& path);

// `work` runs in the child and returns bytes for the parent; `file` names the input in errors.
std::string runIsolated(const std::string& file, const IsolatedOptions& options,
                        const std::function<std::string()>& work);

}  // namespace voxflow

#pragma once
// The `voxflow` command line: run, describe, validate. Kept in a library so tests can drive it
// in-process; main() only forwards argv.
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace voxflow {
class EvaluationContext;
}

namespace voxflow::cli {

// Exit codes (docs/user-guide.md): 0 success, 1 bad input (workspace, data, values),
// 2 bad command line, 3 no usable GL backend or a GL failure, 4 output not writable,
// 5 images differ beyond the tolerance (compare, regress), 6 more memory needed than the
// budget (--max-memory, VOXFLOW_MAX_MEMORY).
enum ExitCode {
  kOk = 0,
  kInputError = 1,
  kUsageError = 2,
  kBackendError = 3,
  kOutputError = 4,
  kCompareFailed = 5,
  kResourceError = 6  // more memory than the budget (--max-memory)
};

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// Called on every evaluation context the commands make, before they use it: voxflow-mpi
// provides its DistributedRender service there (docs/distributed.md). Empty by default.
void setContextHook(std::function<void(EvaluationContext&)> hook);
// `run --frames A:B` renders only the frames this accepts (voxflow-mpi's frame split: each rank
// renders and writes its own frames). Empty by default: every frame.
void setFrameFilter(std::function<bool(int frame)> filter);

// Whether this process writes the commands' result files (bench's CSV, JSON, plot and
// reference images). voxflow-mpi's ranks other than 0 do not. Default: true.
void setWritesResults(bool writes);
// Called by `bench` on every process once its renders are done, with its results' folder:
// voxflow-mpi gathers the ranks' statistics there (a collective step). Empty by default.
void setBenchResultsHook(std::function<void(const std::string& dir)> hook);

// Markdown page of one processor type / index of all (used by `describe --markdown-dir`).
std::string describeText(const std::string& type);
std::string describeMarkdown(const std::string& type);
std::string describeMarkdownIndex();
// "VolumeRaycaster" -> "volume_raycaster": the name its files share (.hpp/.cpp, shader, test, doc).
std::string snakeCase(const std::string& classIdentifier);

}  // namespace voxflow::cli

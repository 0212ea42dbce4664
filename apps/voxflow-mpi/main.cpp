// voxflow-mpi: `voxflow run` over MPI ranks (docs/distributed.md). Every rank loads the workspace
// and renders the samples of its piece of the volume; the ray casters composite the pieces on
// the root, which alone prints and writes exports. A rank that fails ends every rank: the root
// prints the first failed rank's message and every rank exits with its exit code.
#include <mpi.h>

#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/output_file.hpp"
#include "voxflow/distributed/mpi_render.hpp"

namespace {

const char* kHelp =
    "usage: mpirun -n N voxflow-mpi run WORKSPACE [-o OUT] [--set proc.prop=value ...]\n"
    "                                   [--gl auto|egl|osmesa] [-q] [--frames A:B]\n"
    "\n"
    "Renders WORKSPACE as `voxflow run` does, spread over the MPI ranks: each ray caster renders\n"
    "the samples of its rank's piece of the volume (a k-d tree over its bricks) and the pieces "
    "are\n"
    "composited in visibility order on rank 0, which writes the exports and prints the times and "
    "a\n"
    "table of the ranks (bricks, active bricks, render and compositing time, bytes sent).\n";

// The message of a failed command from what it wrote on its error stream.
std::string errorMessage(const std::string& err) {
  const std::string prefix = "voxflow: error: ";
  const auto at = err.rfind(prefix);
  std::string m = at == std::string::npos ? err : err.substr(at + prefix.size());
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m.empty() ? "failed (no message)" : m;
}

}  // namespace

int main(int argc, char** argv) {
  voxflow::installTemporaryFileCleanup();
  MPI_Init(&argc, &argv);
  int code = 0;
  {
    auto ranks = std::make_shared<voxflow::distributed::MpiRender>();
    const bool root = ranks->isRoot();
    std::vector<std::string> args(argv + 1, argv + argc);
    std::ostringstream rankOut, rankErr;
    std::ostream& out = root ? std::cout : rankOut;
    std::ostream& err = root ? std::cerr : rankErr;
    bool quiet = false;
    for (const auto& a : args) quiet = quiet || a == "-q" || a == "--quiet";
    int rc;
    if (args.empty() || args[0] == "-h" || args[0] == "--help") {
      out << kHelp;
      rc = args.empty() ? voxflow::cli::kUsageError : voxflow::cli::kOk;
    } else if (args[0] != "run") {
      err << "voxflow: error: voxflow-mpi runs 'run' only, got '" << args[0]
          << "' (see 'voxflow-mpi --help')\n";
      rc = voxflow::cli::kUsageError;
    } else {
      voxflow::cli::setContextHook([ranks](voxflow::EvaluationContext& ctx) {
        ctx.provideInstance<voxflow::distributed::DistributedRender>(ranks);
      });
      rc = voxflow::cli::run(args, out, err);
    }
    const auto failure = ranks->finish(rc == 0, rc, rc == 0 ? "" : errorMessage(rankErr.str()));
    if (failure) {
      // The root printed its own failure, and one raised on every rank; not yet one found now.
      if (root && failure->rank != 0 && !failure->raised) {
        std::cerr << "voxflow: error: rank " << failure->rank << " of " << ranks->ranks()
                  << " failed: " << failure->message << "\n";
      }
      code = rc != 0 ? rc : failure->exitCode;
    } else {
      const auto stats = ranks->gatherStatistics();
      if (root && !quiet && args.size() > 1 && args[1] != "-h" && args[1] != "--help") {
        std::cout << "ranks: " << ranks->ranks() << "\n"
                  << voxflow::distributed::formatStatistics(stats);
      }
    }
  }
  // No rank leaves before the root has printed: mpirun ends the others once one exits non-zero.
  std::cout << std::flush;
  std::cerr << std::flush;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  return code;
}

// voxflow-mpi: `voxflow run` over MPI ranks (docs/distributed.md). Every rank loads the workspace
// and renders the samples of its piece of the volume; the ray casters composite the pieces on
// the root, which alone prints and writes exports. A rank that fails ends every rank: the root
// prints the first failed rank's message and every rank exits with its exit code.
#include <mpi.h>

#include <cstdio>
#include <filesystem>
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
    "                                   [--parallel data|views|frames]\n"
    "                                   [--compositing auto|direct|binary-swap|tree-swap]\n"
    "       mpirun -n N voxflow-mpi bench WORKSPACE [bench's options] [--parallel data|views]\n"
    "                                   [--compositing auto|direct|binary-swap|tree-swap]\n"
    "\n"
    "Renders WORKSPACE as `voxflow run` does, spread over the MPI ranks: each ray caster renders\n"
    "the samples of its rank's piece of the volume (a k-d tree over its bricks) and the pieces "
    "are\n"
    "composited in visibility order on rank 0, which writes the exports and prints the times and "
    "a\n"
    "table of the ranks (bricks, active bricks, render and compositing time, bytes sent).\n"
    "`bench` runs voxflow's bench the same way (every render over the ranks): rank 0 writes its\n"
    "results, and ranks.csv and ranks.json (one row per rank) beside them.\n"
    "\n"
    "  --parallel data    sort-last over pieces of the volume (the default without --frames)\n"
    "  --parallel views   each rank renders the whole volume for the views v of a multi-view\n"
    "                     image (a light field, a quilt) with v % N == its rank; rank 0\n"
    "                     gathers them (a one-view workspace is rank 0's alone)\n"
    "  --parallel frames  with --frames A:B, each rank renders whole frames f with\n"
    "                     f % N == its rank and writes their exports itself (the default\n"
    "                     with --frames)\n"
    "  --compositing M    direct (any rank count: N - 1 messages a rank), binary-swap (a\n"
    "                     power of two of ranks: log2 N rounds of one message), tree-swap\n"
    "                     (binary swap along the k-d tree for any rank count: log2 N rounds,\n"
    "                     rounded up, of a few messages), or auto (the default: binary swap\n"
    "                     for powers of two, else tree swap)\n";

// The message of a failed command from what it wrote on its error stream.
std::string errorMessage(const std::string& err) {
  const std::string prefix = "voxflow: error: ";
  const auto at = err.rfind(prefix);
  std::string m = at == std::string::npos ? err : err.substr(at + prefix.size());
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m.empty() ? "failed (no message)" : m;
}

// ranks.csv and ranks.json next to bench's results: one row per rank (docs/distributed.md).
void writeRankStatistics(const std::string& dir,
                         const std::vector<voxflow::distributed::RankStatistics>& stats,
                         bool views) {
  std::ostringstream csv, json;
  csv << "rank,bricks,active_bricks,file_bytes,gpu_volume_bytes,views,renders,render_ms,"
         "composite_ms,bytes_sent\n";
  json << "{\n  \"parallel\": \"" << (views ? "views" : "data") << "\",\n  \"ranks\": [\n";
  for (std::size_t i = 0; i < stats.size(); ++i) {
    const auto& s = stats[i];
    csv << s.rank << "," << s.bricks << "," << s.activeBricks << "," << s.fileBytes << ","
        << s.volumeBytes << "," << s.views << "," << s.renders << "," << s.renderMs << ","
        << s.compositeMs << "," << s.bytesSent << "\n";
    json << "    {\"rank\": " << s.rank << ", \"bricks\": " << s.bricks
         << ", \"active_bricks\": " << s.activeBricks << ", \"file_bytes\": " << s.fileBytes
         << ", \"gpu_volume_bytes\": " << s.volumeBytes << ", \"views\": " << s.views
         << ", \"renders\": " << s.renders << ", \"render_ms\": " << s.renderMs
         << ", \"composite_ms\": " << s.compositeMs << ", \"bytes_sent\": " << s.bytesSent << "}"
         << (i + 1 < stats.size() ? "," : "") << "\n";
  }
  json << "  ]\n}\n";
  const std::filesystem::path d(dir);
  std::filesystem::create_directories(d);
  voxflow::writeFileAtomically(d / "ranks.csv", csv.str());
  voxflow::writeFileAtomically(d / "ranks.json", json.str());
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
    bool quiet = false, frames = false;
    std::string parallel, compositing = "auto";
    // voxflow-mpi's own options, taken out before the arguments go to `run`.
    auto takeOption = [&](std::size_t& i, const std::string& name, std::string& value) {
      const auto at = args.begin() + static_cast<std::ptrdiff_t>(i);
      if (args[i] == name && i + 1 < args.size()) {
        value = args[i + 1];
        args.erase(at, at + 2);
      } else if (args[i].rfind(name + "=", 0) == 0) {
        value = args[i].substr(name.size() + 1);
        args.erase(at);
      } else {
        return false;
      }
      --i;
      return true;
    };
    for (std::size_t i = 0; i < args.size(); ++i) {
      quiet = quiet || args[i] == "-q" || args[i] == "--quiet";
      frames = frames || args[i] == "--frames" || args[i].rfind("--frames=", 0) == 0;
      if (takeOption(i, "--parallel", parallel)) continue;
      takeOption(i, "--compositing", compositing);
    }
    // bench's --frames N is a count of renders, not run's range of a sequence's frames.
    const bool bench = !args.empty() && args[0] == "bench";
    frames = frames && !bench;
    if (parallel.empty()) parallel = frames ? "frames" : "data";
    int rc;
    int framesRendered = 0;
    if (args.empty() || args[0] == "-h" || args[0] == "--help") {
      out << kHelp;
      rc = args.empty() ? voxflow::cli::kUsageError : voxflow::cli::kOk;
    } else if (args[0] != "run" && !bench) {
      err << "voxflow: error: voxflow-mpi runs 'run' and 'bench' only, got '" << args[0]
          << "' (see 'voxflow-mpi --help')\n";
      rc = voxflow::cli::kUsageError;
    } else if (bench && parallel == "frames") {
      err << "voxflow: error: bench splits data or views over the ranks, not frames\n";
      rc = voxflow::cli::kUsageError;
    } else if (parallel != "data" && parallel != "views" && parallel != "frames") {
      err << "voxflow: error: --parallel must be data, views or frames, got '" << parallel << "'\n";
      rc = voxflow::cli::kUsageError;
    } else if (parallel == "frames" && !frames) {
      err << "voxflow: error: --parallel frames needs --frames A:B\n";
      rc = voxflow::cli::kUsageError;
    } else if (compositing != "auto" && compositing != "direct" && compositing != "binary-swap" &&
               compositing != "tree-swap") {
      err << "voxflow: error: --compositing must be auto, direct, binary-swap or tree-swap, got '"
          << compositing << "'\n";
      rc = voxflow::cli::kUsageError;
    } else if (compositing == "binary-swap" && ranks->ranks() > 1 &&
               (ranks->ranks() & (ranks->ranks() - 1)) != 0) {
      err << "voxflow: error: --compositing binary-swap needs a power of two of ranks, not "
          << ranks->ranks() << "\n";
      rc = voxflow::cli::kUsageError;
    } else {
      using Compositing = voxflow::distributed::MpiRender::Compositing;
      ranks->setCompositing(compositing == "direct"        ? Compositing::DirectSend
                            : compositing == "binary-swap" ? Compositing::BinarySwap
                            : compositing == "tree-swap"   ? Compositing::TreeSwap
                                                           : Compositing::Auto);
      ranks->setSplitsViews(parallel == "views");
      // Only rank 0 writes bench's results; every rank adds its row to ranks.csv/ranks.json.
      voxflow::cli::setWritesResults(root);
      voxflow::cli::setBenchResultsHook(
          [ranks, root, views = parallel == "views"](const std::string& dir) {
            const auto stats = ranks->gatherStatistics();
            if (root) writeRankStatistics(dir, stats, views);
          });
      if (parallel == "data" || parallel == "views") {
        voxflow::cli::setContextHook([ranks](voxflow::EvaluationContext& ctx) {
          ctx.provideInstance<voxflow::distributed::DistributedRender>(ranks);
        });
      } else {
        // Whole frames, round robin; each rank writes its own exports (no service: one process's
        // render of each frame).
        voxflow::cli::setFrameFilter([&, n = ranks->ranks(), r = ranks->rank()](int f) {
          const bool mine = f % n == r;
          framesRendered += mine ? 1 : 0;
          return mine;
        });
      }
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
      ranks->recordFrames(framesRendered);
      const auto stats = ranks->gatherStatistics();
      if (root && !quiet && args.size() > 1 && args[1] != "-h" && args[1] != "--help") {
        std::cout << "ranks: " << ranks->ranks() << " (parallel: " << parallel;
        if (parallel == "data") std::cout << ", " << ranks->compositingName();
        std::cout << ")\n";
        if (parallel == "data" || parallel == "views") {
          std::cout << voxflow::distributed::formatStatistics(stats, parallel == "views");
        } else {
          std::cout << "rank  frames\n";
          for (const auto& st : stats) std::printf("%4d  %6d\n", st.rank, st.frames);
        }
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

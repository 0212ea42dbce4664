#pragma once
// Pieces the command implementations share (cli.cpp, quality.cpp).
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "output/image_export.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/network.hpp"

namespace voxflow::cli {

// setWritesResults / setBenchResultsHook (cli.hpp).
bool writesResults();
const std::function<void(const std::string& dir)>& benchResultsHook();

inline Error usage(const std::string& msg) {
  return Error(msg, {}, ErrorKind::Usage);
}

struct Options {
  std::vector<std::string> positional;
  std::vector<std::string> sets;
  std::string output;
  std::string gl = "auto";
  std::string markdownDir;
  bool quiet = false;
  bool help = false;
  std::map<std::string, std::vector<std::string>> values;  // command-specific "--name value"
  std::set<std::string> flags;                             // command-specific "--name"

  bool flag(const std::string& name) const { return flags.count(name) > 0; }
  // The last value of `name`, or `fallback`.
  std::string value(const std::string& name, const std::string& fallback = {}) const {
    auto it = values.find(name);
    return it == values.end() || it->second.empty() ? fallback : it->second.back();
  }
};

// Which common options a command accepts (each command rejects the others).
enum OptionSet : unsigned { kSet = 1, kOutput = 2, kBackend = 4, kQuiet = 8, kMarkdown = 16 };

Options parse(const std::vector<std::string>& args, std::size_t first, unsigned allowed,
              const std::vector<std::string>& valueOptions = {},
              const std::vector<std::string>& flags = {});

std::vector<ImageExport*> exports(Network& net);
// Loads positional[0] and applies the --set assignments.
std::unique_ptr<Network> loadWithSets(const Options& o);
// -o for run: the single export's file, or a folder for several.
void applyOutput(Network& net, const std::string& output);

// An evaluation context whose GL context is created on first use on `backend` (printing what
// it got unless `quiet`), with a shader cache and progress messages on `err`.
std::unique_ptr<EvaluationContext> makeEvaluationContext(const std::string& backend, bool quiet,
                                                         std::ostream& out, std::ostream& err);
// GPU timers for GPU processors of `ctx` (wall-only on OSMesa).
Evaluator::GpuTimerFactory gpuTimers(EvaluationContext& ctx);

// What `validate` checks without reading data, shared by `run` (before any work) and `info`:
// a schedule that is not empty, static processor checks, connected inports, writable outputs.
// Returns the schedule.
std::vector<Processor*> checkLikeARun(Network& net, const std::string& workspace);
// Parses "0.004", "1/255" or "2/255".
double parseFraction(const std::string& text, const std::string& what);

int cmdCompare(const Options& o, std::ostream& out, std::ostream& err);
int cmdRegress(const Options& o, std::ostream& out, std::ostream& err);
int cmdBench(const Options& o, std::ostream& out, std::ostream& err);
int cmdInfo(const Options& o, std::ostream& out, std::ostream& err);

}  // namespace voxflow::cli

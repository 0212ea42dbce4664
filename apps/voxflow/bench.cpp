// `voxflow bench`: error against run time for every ray caster of a workspace, over parameter
// sweeps and camera orbits, with CSV, JSON and (through bench/plot_bench.py) a plot.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

#include "cli.hpp"
#include "cli_internal.hpp"
#include "voxflow/core/render_description.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/raycasting/raycaster_base.hpp"
#include "voxflow/reference/converged_reference.hpp"
#include "voxflow/reference/image_metrics.hpp"

namespace voxflow::cli {

namespace fs = std::filesystem;

namespace {

const char* kBenchHelp =
    "usage: voxflow bench WORKSPACE [--sweep proc.prop=v1,v2,...] [--orbit N] [--frames N]\n"
    "                     [--rounds N]\n"
    "                     [--set proc.prop=value ...] [--reference-rate R]\n"
    "                     [--reference-tolerance T] [--reference-max-rate M] [--no-reference]\n"
    "                     [--write-reference] [--baseline RAYCASTER] [--warm-up-once] [--peak]\n"
    "                     [-o DIR]\n"
    "                     [--gl auto|egl|osmesa] [-q]\n"
    "\n"
    "For every configuration (the product of all --sweep lists) and every camera of an orbit\n"
    "of N views around the look-at point (default 1: the workspace's camera), renders N frames\n"
    "(default 5, after one warm-up) and records each ray caster's wall and GPU time (median,\n"
    "min, max), the peak CPU memory and the GPU texture/buffer bytes, and its error against the\n"
    "reference renderer (pre-integrated, no early termination). The reference's own error is\n"
    "estimated as the largest channel change between R and 2R samples per voxel (default R 8),\n"
    "doubling until it is at most T (default 0.25/255) or the rate reaches M (default 128); the\n"
    "estimate, the rate and whether it converged go into every row. --write-reference writes\n"
    "each reference image (linear RGBA, OpenEXR) to DIR/reference/. Writes\n"
    "bench.csv, bench.json and, when Python with matplotlib is found ($VOXFLOW_BENCH_PYTHON, or\n"
    "build/bench-venv made by 'make bench'), an error-against-time plot bench.png with the\n"
    "Pareto front marked, to DIR (default out/bench/<workspace name>/).\n"
    "\n"
    "--baseline RAYCASTER compares every ray caster with that one, side by side in the same run:\n"
    "the speed-up (its median wall time over theirs) and the largest per-channel difference of\n"
    "their images over all views. --no-reference skips the reference renderer (minutes per view\n"
    "on large images); the error columns are then left empty. --warm-up-once warms up on the\n"
    "first view of each configuration only (later views differ only in the camera).\n"
    "\n"
    "Ray casters that count their samples (brute force, octree, BVH) render each view once\n"
    "more, untimed, with their statistics on: samples per frame and per second of median wall\n"
    "time go into every row (Msample/s in the table).\n"
    "\n"
    "--peak measures, once per configuration, each ray caster's sampling loop alone\n"
    "(glsl/sampling_loop.comp: its shader variant's sample work on rays along the volume's z axis\n"
    "that all take the same number of samples, with no entry/exit points, traversal or early\n"
    "termination): samples per second fetching only, fetching and classifying, and whole\n"
    "samples (the peak), the same loop in C++ with SIMD on every CPU thread where it covers the\n"
    "variant (point-sampled, unshaded), and each caster's share of its peak "
    "(docs/performance.md).\n"
    "\n"
    "--rounds N runs all configurations N times over, in turn (default 1: each configuration's\n"
    "frames one after another), so that a machine whose speed drifts slows every\n"
    "configuration alike; the times are over all rounds, the errors from the first.\n";

// Splits "a,b,[1,2],c" at commas outside brackets and braces.
std::vector<std::string> splitValues(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char c : s) {
    if (c == '[' || c == '{') ++depth;
    if (c == ']' || c == '}') --depth;
    if (c == ',' && depth == 0) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

struct Sweep {
  std::string path;  // proc.prop
  std::vector<std::string> values;
};

struct Stats {
  double median = 0, min = 0, max = 0;
};
Stats stats(std::vector<double> v) {
  if (v.empty()) return {-1, -1, -1};
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front(), v.back()};
}

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux reports KiB
}

Camera orbitCamera(const Camera& c, int i, int n) {
  if (n <= 1) return c;
  const double angle = 2.0 * 3.14159265358979323846 * i / n;
  const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), angle, glm::normalize(c.up));
  Camera o = c;
  o.lookFrom = c.lookTo + glm::dvec3(rot * glm::dvec4(c.lookFrom - c.lookTo, 0.0));
  return o;
}

// Numbers that may be missing (NaN): an empty CSV field, a JSON null.
std::string csvNumber(double v) {
  if (std::isnan(v)) return "";
  std::ostringstream s;
  s << v;
  return s.str();
}
std::string jsonNumber(double v) {
  return std::isnan(v) ? "null" : csvNumber(v);
}

std::string jsonEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

// Takes a ray caster's image so the evaluator renders it, without writing files.
class BenchSink : public Processor {
 public:
  BenchSink() { addPort(image); }
  const ProcessorInfo& info() const override {
    static const ProcessorInfo i{"BenchSink",       "Bench Sink", "bench",
                                 "Keeps an image.", true,         false};
    return i;
  }
  void process(EvaluationContext&) override {}
  DataInport<Image> image{"image", "The ray caster's image."};
};

struct Row {
  std::string raycaster, type, config;
  std::vector<std::string> assignments;  // one per sweep, in --sweep order
  int views = 0, frames = 0, rounds = 0;
  std::size_t timedFrames = 0;  // frames timed over all views and rounds
  Stats wall, gpu;
  double rmse = 0, psnr = 0, maxAbs = 0, meanAbs = 0, failFraction = 0;
  double speedup = NAN;           // baseline median wall time / this one's
  double maxAbsVsBaseline = NAN;  // largest per-channel difference to the baseline's image
  double peakRssMiB = 0;
  std::size_t gpuBytes = 0;
  // Samples its rays took per frame (mean over the views) and per second of median wall time;
  // NaN for a ray caster that cannot count them.
  double samplesPerFrame = NAN, samplesPerSecond = NAN;
  // With --peak: its sampling loop's rates (samples per second) at each stage, the C++ loop's,
  // and its own rate's share of the whole-sample loop's.
  double loopFetch = NAN, loopClassify = NAN, loopPeak = NAN, cpuLoop = NAN, peakShare = NAN;
  std::string cpuLoopIsa;
  // The references of its views: the finest rate, the largest error estimate, all converged.
  double referenceRate = NAN, referenceError = NAN;
  bool referenceConverged = true;
  std::vector<std::string> referenceImages;  // with --write-reference
};

// A reference image with what is known of it, and its file when written.
struct CachedReference {
  reference::ConvergedReference ref;
  std::string file;
};

// What `voxflow bench` was asked to do.
struct BenchSettings {
  int orbit = 1, frames = 5, rounds = 1;
  reference::ConvergenceOptions refOpt;
  bool withReference = true, writeReference = false, warmUpOnce = false, peak = false;
  std::string baselineId;
  std::vector<Sweep> sweeps;
  fs::path workspace, dir;
};

BenchSettings parseBenchSettings(const Options& o) {
  BenchSettings b;
  b.orbit = static_cast<int>(parseFraction(o.value("--orbit", "1"), "--orbit"));
  b.frames = static_cast<int>(parseFraction(o.value("--frames", "5"), "--frames"));
  b.rounds = static_cast<int>(parseFraction(o.value("--rounds", "1"), "--rounds"));
  if (b.orbit < 1 || b.frames < 1 || b.rounds < 1) {
    throw usage("--orbit, --frames and --rounds must be at least 1");
  }
  reference::ConvergenceOptions& refOpt = b.refOpt;
  refOpt.startRate = parseFraction(o.value("--reference-rate", "8"), "--reference-rate");
  refOpt.tolerance =
      parseFraction(o.value("--reference-tolerance", "0.25/255"), "--reference-tolerance");
  refOpt.maxRate = parseFraction(o.value("--reference-max-rate", "128"), "--reference-max-rate");
  if (!(refOpt.startRate > 0.0)) throw usage("--reference-rate must be positive");
  if (!(refOpt.tolerance >= 0.0)) throw usage("--reference-tolerance must be >= 0");
  if (!(refOpt.maxRate >= 2.0 * refOpt.startRate)) {
    throw usage(
        "--reference-max-rate must be at least twice --reference-rate (the estimate "
        "needs two images)");
  }
  b.withReference = !o.flag("--no-reference");
  b.writeReference = o.flag("--write-reference");
  if (b.writeReference && !b.withReference) {
    throw usage("--write-reference and --no-reference exclude each other");
  }
  b.warmUpOnce = o.flag("--warm-up-once");
  b.peak = o.flag("--peak");
  b.baselineId = o.value("--baseline", "");
  if (auto it = o.values.find("--sweep"); it != o.values.end()) {
    for (const std::string& s : it->second) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) throw usage("--sweep needs proc.prop=v1,v2,...: '" + s + "'");
      b.sweeps.push_back({s.substr(0, eq), splitValues(s.substr(eq + 1))});
    }
  }
  b.workspace = o.positional[0];
  b.dir = o.output.empty() ? fs::path("out/bench") / b.workspace.stem() : fs::path(o.output);
  return b;
}

// The configurations: the product of the sweeps, each a list of assignments.
std::vector<std::vector<std::string>> configurations(const std::vector<Sweep>& sweeps) {
  std::vector<std::vector<std::string>> configs{{}};
  for (const Sweep& s : sweeps) {
    std::vector<std::vector<std::string>> next;
    for (const auto& c : configs) {
      for (const auto& v : s.values) {
        auto d = c;
        d.push_back(s.path + "=" + v);
        next.push_back(d);
      }
    }
    configs = next;
  }
  return configs;
}

// A ray caster's sampling loop alone (--peak), samples per second.
struct LoopRates {
  double fetch = NAN, classify = NAN, sample = NAN, cpu = NAN;
  std::string cpuIsa;
};

// What one configuration measured, per ray caster.
struct Measurements {
  std::map<Processor*, LoopRates> loops;
  std::map<Processor*, std::vector<double>> wall, gpu;
  std::map<Processor*, std::vector<reference::ImageMetrics>> errors;
  std::map<Processor*, std::vector<const CachedReference*>> usedReferences;
  std::map<Processor*, double> maxVsBaseline;
  std::map<Processor*, double> samples;  // samples taken, summed over the views
  std::size_t gpuBytes = 0;
};

Row summarise(Processor* p, const Measurements& m, const BenchSettings& b, Processor* baseline,
              const std::vector<std::string>& config, const std::string& configText) {
  auto at = [](const auto& map, Processor* key) {
    using V = typename std::decay_t<decltype(map)>::mapped_type;
    const auto it = map.find(key);
    return it == map.end() ? V{} : it->second;
  };
  Row r;
  r.raycaster = p->identifier();
  r.type = p->info().classIdentifier;
  r.config = configText;
  r.assignments = config;
  r.views = b.orbit;
  r.frames = b.frames;
  r.rounds = b.rounds;
  r.timedFrames = at(m.wall, p).size();
  r.wall = stats(at(m.wall, p));
  r.gpu = stats(at(m.gpu, p));
  const auto errors = at(m.errors, p);
  for (const auto& e : errors) {
    r.rmse += e.rmse / static_cast<double>(errors.size());
    r.maxAbs = std::max(r.maxAbs, e.maxAbs);
    r.meanAbs += e.meanAbs / static_cast<double>(errors.size());
    r.failFraction += e.failFraction() / static_cast<double>(errors.size());
  }
  r.psnr = r.rmse > 0 ? 20.0 * std::log10(1.0 / r.rmse) : INFINITY;
  if (!b.withReference) r.rmse = r.psnr = r.maxAbs = r.meanAbs = r.failFraction = NAN;
  for (const CachedReference* c : at(m.usedReferences, p)) {
    r.referenceRate =
        std::isnan(r.referenceRate) ? c->ref.rate : std::max(r.referenceRate, c->ref.rate);
    r.referenceError = std::isnan(r.referenceError)
                           ? c->ref.errorEstimate
                           : std::max(r.referenceError, c->ref.errorEstimate);
    r.referenceConverged = r.referenceConverged && c->ref.converged;
    if (!c->file.empty()) r.referenceImages.push_back(c->file);
  }
  if (baseline) {
    r.speedup = stats(at(m.wall, baseline)).median / r.wall.median;
    r.maxAbsVsBaseline = at(m.maxVsBaseline, p);
  }
  r.peakRssMiB = peakRssMiB();
  r.gpuBytes = m.gpuBytes;
  if (const auto it = m.samples.find(p); it != m.samples.end()) {
    r.samplesPerFrame = it->second / static_cast<double>(b.orbit);
    r.samplesPerSecond = r.samplesPerFrame / (r.wall.median / 1000.0);
  }
  if (const auto it = m.loops.find(p); it != m.loops.end()) {
    r.loopFetch = it->second.fetch;
    r.loopClassify = it->second.classify;
    r.loopPeak = it->second.sample;
    r.cpuLoop = it->second.cpu;
    r.cpuLoopIsa = it->second.cpuIsa;
    r.peakShare = r.samplesPerSecond / r.loopPeak;
  }
  return r;
}

// bench.csv and bench.json in b.dir.
// A configuration whose render failed: its assignments and the error, in words.
struct FailedConfiguration {
  std::string config, error;
};

void writeResults(const std::vector<Row>& rows, const std::vector<FailedConfiguration>& failed,
                  const BenchSettings& b, const Options& o, const std::string& glDescription) {
  const reference::ConvergenceOptions& refOpt = b.refOpt;
  const bool withReference = b.withReference;
  const int orbit = b.orbit, frames = b.frames;
  const fs::path& dir = b.dir;
  const fs::path& workspace = b.workspace;
  const std::string& baselineId = b.baselineId;
  // CSV and JSON.
  std::ostringstream csv, json;
  csv << "raycaster,type,config,views,frames,wall_median_ms,wall_min_ms,wall_max_ms,"
         "gpu_median_ms,gpu_min_ms,gpu_max_ms,rmse,psnr_db,max_abs,mean_abs,fail_fraction_1_255,"
         "peak_rss_mib,gpu_bytes,speedup_vs_baseline,max_abs_vs_baseline,reference_rate,"
         "reference_error_estimate,reference_converged,samples_per_frame,samples_per_second,"
         "loop_fetch_samples_per_second,loop_classify_samples_per_second,"
         "loop_peak_samples_per_second,cpu_loop_samples_per_second,share_of_peak\n";
  json << "{\n  \"workspace\": \"" << jsonEscape(workspace.string()) << "\",\n  \"config\": {"
       << "\"views\": " << orbit << ", \"frames\": " << frames << ", \"rounds\": " << b.rounds
       << ", \"reference_start_rate\": " << (withReference ? refOpt.startRate : 0.0)
       << ", \"reference_tolerance\": " << refOpt.tolerance
       << ", \"reference_max_rate\": " << refOpt.maxRate << ", \"baseline\": \""
       << jsonEscape(baselineId) << "\", \"peak\": " << (b.peak ? "true" : "false")
       << ", \"gl\": \"" << jsonEscape(glDescription) << "\", \"sets\": [";
  for (std::size_t i = 0; i < o.sets.size(); ++i)
    json << (i ? ", " : "") << "\"" << jsonEscape(o.sets[i]) << "\"";
  json << "]},\n  \"results\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    csv << r.raycaster << "," << r.type << ",\"" << r.config << "\"," << r.views << "," << r.frames
        << "," << r.wall.median << "," << r.wall.min << "," << r.wall.max << "," << r.gpu.median
        << "," << r.gpu.min << "," << r.gpu.max << "," << csvNumber(r.rmse) << ","
        << csvNumber(r.psnr) << "," << csvNumber(r.maxAbs) << "," << csvNumber(r.meanAbs) << ","
        << csvNumber(r.failFraction) << "," << r.peakRssMiB << "," << r.gpuBytes << ","
        << csvNumber(r.speedup) << "," << csvNumber(r.maxAbsVsBaseline) << ","
        << csvNumber(r.referenceRate) << "," << csvNumber(r.referenceError) << ","
        << (withReference ? (r.referenceConverged ? "yes" : "no") : "") << ","
        << csvNumber(r.samplesPerFrame) << "," << csvNumber(r.samplesPerSecond) << ","
        << csvNumber(r.loopFetch) << "," << csvNumber(r.loopClassify) << ","
        << csvNumber(r.loopPeak) << "," << csvNumber(r.cpuLoop) << "," << csvNumber(r.peakShare)
        << "\n";
    json << "    {\"raycaster\": \"" << r.raycaster << "\", \"type\": \"" << r.type
         << "\", \"config\": \"" << jsonEscape(r.config) << "\", \"assignments\": [";
    for (std::size_t k = 0; k < r.assignments.size(); ++k) {
      json << (k ? ", " : "") << "\"" << jsonEscape(r.assignments[k]) << "\"";
    }
    json << "], \"timed_frames\": " << r.timedFrames
         << ", \"wall_ms\": {\"median\": " << r.wall.median << ", \"min\": " << r.wall.min
         << ", \"max\": " << r.wall.max << "}, \"gpu_ms\": {\"median\": " << r.gpu.median
         << ", \"min\": " << r.gpu.min << ", \"max\": " << r.gpu.max
         << "}, \"rmse\": " << jsonNumber(r.rmse)
         << ", \"psnr_db\": " << jsonNumber(std::isinf(r.psnr) ? 999.0 : r.psnr)
         << ", \"max_abs\": " << jsonNumber(r.maxAbs) << ", \"mean_abs\": " << jsonNumber(r.meanAbs)
         << ", \"fail_fraction\": " << jsonNumber(r.failFraction)
         << ", \"peak_rss_mib\": " << r.peakRssMiB << ", \"gpu_bytes\": " << r.gpuBytes
         << ", \"speedup_vs_baseline\": " << jsonNumber(r.speedup)
         << ", \"max_abs_vs_baseline\": " << jsonNumber(r.maxAbsVsBaseline)
         << ", \"reference_rate\": " << jsonNumber(r.referenceRate)
         << ", \"reference_error_estimate\": " << jsonNumber(r.referenceError)
         << ", \"reference_converged\": "
         << (withReference ? (r.referenceConverged ? "true" : "false") : "null")
         << ", \"samples_per_frame\": " << jsonNumber(r.samplesPerFrame)
         << ", \"samples_per_second\": " << jsonNumber(r.samplesPerSecond)
         << ", \"loop_fetch_samples_per_second\": " << jsonNumber(r.loopFetch)
         << ", \"loop_classify_samples_per_second\": " << jsonNumber(r.loopClassify)
         << ", \"loop_peak_samples_per_second\": " << jsonNumber(r.loopPeak)
         << ", \"cpu_loop_samples_per_second\": " << jsonNumber(r.cpuLoop)
         << ", \"cpu_loop_instruction_set\": \"" << jsonEscape(r.cpuLoopIsa) << "\""
         << ", \"share_of_peak\": " << jsonNumber(r.peakShare) << ", \"reference_images\": [";
    for (std::size_t k = 0; k < r.referenceImages.size(); ++k) {
      json << (k ? ", " : "") << "\"" << jsonEscape(r.referenceImages[k]) << "\"";
    }
    json << "]}" << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  json << "  ],\n  \"failed\": [";
  for (std::size_t i = 0; i < failed.size(); ++i) {
    json << (i ? ", " : "") << "{\"config\": \"" << jsonEscape(failed[i].config)
         << "\", \"error\": \"" << jsonEscape(failed[i].error) << "\"}";
  }
  json << "]\n}\n";
  fs::create_directories(dir);  // only now: a failed run leaves no empty folder behind
  writeFileAtomically(dir / "bench.csv", csv.str());
  writeFileAtomically(dir / "bench.json", json.str());
}

// The table on the terminal.
void printTable(std::ostream& out, const std::vector<Row>& rows, const BenchSettings& b,
                bool baseline) {
  const bool withReference = b.withReference;
  const reference::ConvergenceOptions& refOpt = b.refOpt;
  out << std::left << std::setw(14) << "raycaster" << std::setw(34) << "config" << std::right
      << std::setw(10) << "wall ms" << std::setw(10) << "gpu ms" << std::setw(11) << "RMSE"
      << std::setw(9) << "PSNR" << std::setw(10) << "max/255" << std::setw(10) << "mean/255"
      << std::setw(10) << "ref rate" << std::setw(12) << "ref err/255" << std::setw(11)
      << "Msample/s";
  if (b.peak) out << std::setw(8) << "% peak";
  if (baseline) out << std::setw(10) << "speed-up" << std::setw(14) << "vs base /255";
  out << "\n";
  for (const Row& r : rows) {
    out << std::left << std::setw(14) << r.raycaster << std::setw(34)
        << (r.config.empty() ? "(as shipped)" : r.config) << std::right << std::fixed
        << std::setprecision(2) << std::setw(10) << r.wall.median << std::setw(10) << r.gpu.median
        << std::setprecision(6) << std::setw(11) << r.rmse << std::setprecision(1) << std::setw(9)
        << r.psnr << std::setw(10) << r.maxAbs * 255.0 << std::setprecision(3) << std::setw(10)
        << r.meanAbs * 255.0 << std::setprecision(0) << std::setw(10) << r.referenceRate
        << std::setprecision(3) << std::setw(12) << r.referenceError * 255.0 << std::setprecision(1)
        << std::setw(11) << r.samplesPerSecond / 1e6
        << (withReference && !r.referenceConverged ? " (not converged)" : "");
    if (b.peak) out << std::setprecision(0) << std::setw(8) << 100.0 * r.peakShare;
    if (baseline) {
      out << std::setprecision(2) << std::setw(10) << r.speedup << std::setprecision(3)
          << std::setw(14) << r.maxAbsVsBaseline * 255.0;
    }
    out << "\n";
  }
  if (b.peak) {
    out << "\nsampling loop alone (Msample/s; docs/performance.md):\n"
        << std::left << std::setw(14) << "raycaster" << std::setw(34) << "config" << std::right
        << std::setw(10) << "fetch" << std::setw(10) << "+classify" << std::setw(10) << "sample"
        << std::setw(10) << "C++ SIMD"
        << "\n";
    for (const Row& r : rows) {
      out << std::left << std::setw(14) << r.raycaster << std::setw(34)
          << (r.config.empty() ? "(as shipped)" : r.config) << std::right << std::fixed
          << std::setprecision(1) << std::setw(10) << r.loopFetch / 1e6 << std::setw(10)
          << r.loopClassify / 1e6 << std::setw(10) << r.loopPeak / 1e6 << std::setw(10)
          << r.cpuLoop / 1e6 << (r.cpuLoopIsa.empty() ? "" : "  (" + r.cpuLoopIsa + ")") << "\n";
    }
  }
  bool allConverged = true;
  for (const Row& r : rows) allConverged = allConverged && r.referenceConverged;
  if (withReference && !allConverged) {
    out << "warning: some references did not converge to " << refOpt.tolerance * 255.0 << "/255 by "
        << refOpt.maxRate
        << " samples per voxel: their rows' errors are known only to within 'ref err'\n";
  }
}

// The plot, through Python and matplotlib when available.
void plotResults(const fs::path& dir, std::ostream& out, std::ostream& err) {
  std::string python;
  if (const char* env = std::getenv("VOXFLOW_BENCH_PYTHON"); env && *env) {
    python = env;
  } else if (fs::exists("build/bench-venv/bin/python")) {
    python = "build/bench-venv/bin/python";
  }
  const fs::path script = fs::path(VOXFLOW_SOURCE_DIR) / "bench" / "plot_bench.py";
  if (python.empty()) {
    out << "no plot: run 'make bench' once to set up Python with matplotlib (or set "
           "VOXFLOW_BENCH_PYTHON)\n";
  } else {
    const std::string cmd = "'" + python + "' '" + script.string() + "' '" +
                            (dir / "bench.json").string() + "' '" + (dir / "bench.png").string() +
                            "'";
    if (std::system(cmd.c_str()) != 0) {
      err << "voxflow: warning: the plot script failed (" << cmd << ")\n";
    } else {
      out << "wrote " << (dir / "bench.png").string() << "\n";
    }
  }
}

// The workspace's network made for measuring: its ray casters (each feeding a sink of its own,
// the exports removed), the baseline among them, and every camera property (the orbit moves
// them all).
struct BenchNetwork {
  std::vector<Processor*> casters;
  Processor* baseline = nullptr;
  std::vector<CameraProperty*> cameras;
};

BenchNetwork prepareBenchNetwork(Network& network, const BenchSettings& b) {
  Network* net = &network;
  const fs::path& workspace = b.workspace;
  const std::string& baselineId = b.baselineId;
  BenchNetwork bn;
  std::vector<Processor*>& casters = bn.casters;
  Processor*& baseline = bn.baseline;
  std::vector<CameraProperty*>& cameras = bn.cameras;
  for (const auto& p : net->processors()) {
    if (dynamic_cast<ReferenceComparable*>(p.get())) casters.push_back(p.get());
  }
  if (casters.empty()) {
    throw Error("the workspace has no ray caster to benchmark", {workspace.string(), 0, {}, {}});
  }
  if (!baselineId.empty()) {
    std::string known;
    for (Processor* p : casters) {
      if (p->identifier() == baselineId) baseline = p;
      known += (known.empty() ? "" : ", ") + p->identifier();
    }
    if (!baseline)
      throw usage("--baseline '" + baselineId + "' is none of the ray casters (" + known + ")");
  }
  // Benchmarks write no exports: each ray caster feeds a sink of its own instead.
  for (ImageExport* e : exports(*net)) net->remove(e->identifier());
  for (Processor* p : casters) {
    auto* port = p->outport("image");
    if (!port) throw Error("ray caster '" + p->identifier() + "' has no 'image' outport");
    Processor& sink = net->add("bench_sink_" + p->identifier(), std::make_unique<BenchSink>());
    net->connect(*port, *sink.inport("image"));
  }
  for (const auto& p : net->processors()) {
    for (Property* prop : p->properties()) {
      if (auto* c = dynamic_cast<CameraProperty*>(prop)) cameras.push_back(c);
    }
  }
  return bn;
}

// Renders once more, untimed, with the counting ray casters' statistics on, and adds the
// samples their rays took to `samples`; then renders again with them off, so that the next
// timed frames find the shaders and resources they are timed with.
void countSamples(const std::vector<Processor*>& casters, Evaluator& evaluator,
                  EvaluationContext& ctx, std::map<Processor*, double>& samples) {
  std::vector<std::pair<Processor*, SampleCounting*>> counting;
  for (Processor* p : casters) {
    if (auto* c = dynamic_cast<SampleCounting*>(p); c && !c->countingProperty().get()) {
      counting.emplace_back(p, c);
    }
  }
  if (counting.empty()) return;
  for (auto& [p, c] : counting) c->countingProperty().set(true);
  evaluator.evaluate(ctx);
  for (auto& [p, c] : counting) {
    double sum = 0.0;
    if (const auto img = c->statisticsPort().data()) {
      const auto& px = img->color();  // RGBA32F, four floats per pixel
      for (std::size_t i = static_cast<std::size_t>(c->samplesChannel()); i < px.size(); i += 4) {
        sum += static_cast<double>(px[i]);
      }
    }
    // Over ranks each counted its own piece's (or views') samples.
    if (ctx.has<distributed::DistributedRender>()) {
      sum = ctx.get<distributed::DistributedRender>().sumOverRanks(sum);
    }
    samples[p] += sum;
    c->countingProperty().set(false);
  }
  evaluator.evaluate(ctx);
}

// --peak: each ray caster's sampling loop alone, at each stage, and in C++ where it covers the
// variant; on the inputs of the render just done.
void measureLoops(const std::vector<Processor*>& casters, EvaluationContext& ctx,
                  std::map<Processor*, LoopRates>& loops) {
  using Stage = RaycasterBase::LoopStage;
  for (Processor* p : casters) {
    auto* c = dynamic_cast<RaycasterBase*>(p);
    if (!c) continue;
    LoopRates& l = loops[p];
    l.fetch = c->measureSamplingLoop(ctx, Stage::Fetch).samplesPerSecond();
    l.classify = c->measureSamplingLoop(ctx, Stage::Classify).samplesPerSecond();
    l.sample = c->measureSamplingLoop(ctx, Stage::Sample).samplesPerSecond();
    if (c->cpuLoopCovers()) {
      l.cpu = c->measureCpuSamplingLoop(3, nullptr, &l.cpuIsa).samplesPerSecond();
    }
  }
}

}  // namespace

int cmdBench(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.help) {
    out << kBenchHelp;
    return kOk;
  }
  if (o.positional.size() != 1) throw usage("bench needs one WORKSPACE");
  const BenchSettings b = parseBenchSettings(o);
  const int orbit = b.orbit, frames = b.frames;
  const reference::ConvergenceOptions& refOpt = b.refOpt;
  const bool withReference = b.withReference;
  const fs::path& dir = b.dir;
  const bool warmUpOnce = b.warmUpOnce, writeReference = b.writeReference;
  auto net = loadWithSets(o);
  for (const Sweep& s : b.sweeps) net->property(s.path);  // fail early on a bad path
  const BenchNetwork bn = prepareBenchNetwork(*net, b);
  const std::vector<Processor*>& casters = bn.casters;
  Processor* const baseline = bn.baseline;
  const std::vector<CameraProperty*>& cameras = bn.cameras;
  const Camera baseCamera = cameras.empty() ? Camera{} : cameras.front()->get();

  const auto configs = configurations(b.sweeps);

  auto ctx = makeEvaluationContext(o.gl, o.quiet, out, err);
  Evaluator evaluator(*net);
  evaluator.setGpuTimerFactory(gpuTimers(*ctx));
  // Keyed by everything a reference depends on, the volume by its identity (never its address:
  // a sweep's next volume can land on a freed one's).
  std::map<std::string, CachedReference> references;
  std::vector<Row> rows;
  const std::size_t totalSteps =
      configs.size() * static_cast<std::size_t>(orbit) * static_cast<std::size_t>(b.rounds);
  std::size_t step = 0;
  auto progress = [&](const std::string& what) {
    if (o.quiet) return;
    const int width = 30;
    const int filled = static_cast<int>(width * step / std::max<std::size_t>(totalSteps, 1));
    err << "\r[" << std::string(static_cast<std::size_t>(filled), '=')
        << std::string(static_cast<std::size_t>(width - filled), ' ') << "] " << step << "/"
        << totalSteps << " " << what << "          " << std::flush;
  };

  // One set of measurements per configuration, filled over the rounds.
  std::vector<Measurements> measured(configs.size());
  auto configTextOf = [](const std::vector<std::string>& config) {
    std::string text;
    for (const auto& a : config) text += (text.empty() ? "" : " ") + a;
    return text;
  };
  // A configuration that fails (a value out of range, a brick size beyond the memory budget) is
  // reported and left out of the later rounds; the others still run. Over ranks, a failure ends
  // every rank at once instead (the ranks agree on it; docs/distributed.md).
  const bool overRanks = ctx->has<distributed::DistributedRender>();
  std::vector<std::optional<Error>> failure(configs.size());
  for (int round = 0; round < b.rounds; ++round) {
    for (std::size_t ci = 0; ci < configs.size(); ++ci) {
      if (failure[ci]) {
        step += static_cast<std::size_t>(orbit);
        continue;
      }
      const auto& config = configs[ci];
      const std::string configText = configTextOf(config);
      const std::size_t stepBefore = step;
      try {
        for (const std::string& a : config) applyPropertyAssignment(*net, a);
        Measurements& m = measured[ci];
        auto& wall = m.wall;
        auto& gpu = m.gpu;
        auto& errors = m.errors;
        auto& usedReferences = m.usedReferences;
        auto& maxVsBaseline = m.maxVsBaseline;
        std::size_t& gpuBytes = m.gpuBytes;
        gl::resetGpuBytesPeak();
        for (int view = 0; view < orbit; ++view) {
          const Camera cam = orbitCamera(baseCamera, view, orbit);
          for (CameraProperty* c : cameras) c->set(cam);
          progress((configText.empty() ? std::string("render") : configText) +
                   (b.rounds > 1 ? " (round " + std::to_string(round + 1) + ")" : ""));
          // Warm-up: uploads, shader compiles (again in each round: the other configurations ran in
          // between). After the first view only a camera moved, and the ray casters' own times do
          // not include the entry/exit points that follow it.
          if (view == 0 || !warmUpOnce) evaluator.evaluate(*ctx);
          for (int f = 0; f < frames; ++f) {
            for (Processor* p : casters) p->invalidate(InvalidationLevel::Output);
            const EvaluationRecord rec = evaluator.evaluate(*ctx);
            for (Processor* p : casters) {
              if (const ProcessorRecord* r = rec.find(p->identifier()); r && r->ran) {
                wall[p].push_back(r->wallMs);
                if (r->gpuMs >= 0) gpu[p].push_back(r->gpuMs);
              }
            }
          }
          gpuBytes = std::max(gpuBytes, gl::gpuBytesPeak());
          // The images are the same in every round: compared once.
          if (round > 0) {
            ++step;
            continue;
          }
          auto imageOf = [](Processor* p) {
            auto* port = dynamic_cast<DataOutport<Image>*>(p->outport("image"));
            if (!port || !port->data())
              throw Error("ray caster '" + p->identifier() + "' has no image output");
            return port->data();
          };
          for (Processor* p : casters) {
            if (baseline) {
              const double d = reference::compareImages(*imageOf(p), *imageOf(baseline)).maxAbs;
              maxVsBaseline[p] = std::max(maxVsBaseline[p], d);
            }
            if (!withReference) continue;
            const RenderDescription scene =
                dynamic_cast<ReferenceComparable*>(p)->renderDescription();
            const std::string key = reference::referenceKey(scene, refOpt);
            auto it = references.find(key);
            if (it == references.end()) {
              reference::ConvergenceOptions co = refOpt;
              co.onRate = [&](double rate) {
                std::ostringstream what;
                what << "reference at " << rate << " samples/voxel";
                progress(what.str());
              };
              CachedReference c{reference::renderConvergedReference(scene, co), {}};
              if (writeReference && writesResults()) {
                const fs::path file =
                    dir / "reference" / ("reference_" + std::to_string(references.size()) + ".exr");
                fs::create_directories(file.parent_path());
                io::writeImage(*c.ref.image, file);
                c.file = file.string();
              }
              it = references.emplace(key, std::move(c)).first;
            }
            usedReferences[p].push_back(&it->second);
            errors[p].push_back(reference::compareImages(*imageOf(p), *it->second.ref.image));
          }
          countSamples(casters, evaluator, *ctx, m.samples);
          if (b.peak && view == 0) {
            progress("sampling loop");
            measureLoops(casters, *ctx, m.loops);
          }
          ++step;
        }
      } catch (const Error& e) {
        if (overRanks) throw;
        failure[ci] = e;
        step = stepBefore + static_cast<std::size_t>(orbit);
        if (!o.quiet) err << "\n";
        err << "voxflow: configuration '" << configText << "' failed: " << e.what() << "\n";
      }
    }
  }
  std::vector<FailedConfiguration> failed;
  for (std::size_t ci = 0; ci < configs.size(); ++ci) {
    if (failure[ci]) {
      failed.push_back({configTextOf(configs[ci]), failure[ci]->what()});
      continue;
    }
    for (Processor* p : casters) {
      rows.push_back(
          summarise(p, measured[ci], b, baseline, configs[ci], configTextOf(configs[ci])));
    }
  }
  if (!o.quiet) err << "\n";

  // Over MPI ranks only rank 0 writes; every rank then hands the folder to the hook, which
  // gathers the ranks' statistics there.
  if (writesResults()) {
    writeResults(rows, failed, b, o,
                 ctx->isCreated<gl::Context>() ? ctx->get<gl::Context>().description() : "");
  }
  printTable(out, rows, b, baseline != nullptr);
  if (benchResultsHook()) benchResultsHook()(dir.string());
  for (const FailedConfiguration& f : failed)
    out << "failed: " << f.config << ": " << f.error << "\n";
  if (writesResults()) {
    out << "wrote " << (dir / "bench.csv").string() << " and bench.json\n";
    if (!rows.empty()) plotResults(dir, out, err);
  }
  if (!failed.empty()) {
    // The exit code of the first failure's kind; the results of the others are written.
    const Error& first = *failure[static_cast<std::size_t>(
        std::find_if(failure.begin(), failure.end(), [](const auto& f) { return f.has_value(); }) -
        failure.begin())];
    throw Error(std::to_string(failed.size()) + " of " + std::to_string(configs.size()) +
                    " configurations failed (the results of the others are written); the first, '" +
                    failed.front().config + "': " + first.message(),
                {}, first.kind());
  }
  return kOk;
}

}  // namespace voxflow::cli

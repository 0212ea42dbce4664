// Clustered-BVH benchmarks (issue 6, the columns of the thesis's Table 6.1): for occupancy
// grids of a thin-strand volume and a dense blob at several leaf sizes, the leaves, the active
// leaves after the transfer-function test and its time, the boxes and clustering time of the
// thesis's greedy-cube method and of run merging, and the BVH build time over the boxes (and
// over one box per active leaf, clustering off). The grids come from the generators' analytic
// leaf ranges, so no voxels are allocated (a 2048^3 blob would be 8 GiB).
// Writes bvh_bench.csv and bvh_bench.json to the output folder and prints a table.
//
//   voxflow_bvh_bench [--strands N] [--blob N] [--leaves 8,16,...] [--max-cube C]
//                     [--file PATH[:LO,HI] ...] [--repeats R] [--out DIR]
// --file adds a real volume (any format voxflow reads), the values in [LO, HI] of its
// normalised range visible (default 0.1, 1).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "voxflow/bvh/bvh.hpp"
#include "voxflow/bvh/clustering.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;

namespace {

double timeMs(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double medianMs(int repeats, const std::function<void()>& f, double* minMs = nullptr) {
  std::vector<double> t;
  for (int i = 0; i < std::max(1, repeats); ++i) t.push_back(timeMs(f));
  std::sort(t.begin(), t.end());
  if (minMs) *minMs = t.front();
  return t[t.size() / 2];
}

// Coarser leaves from finer ones: a coarse leaf's range is the union of its children's.
io::LeafRanges coarsen(const io::LeafRanges& fine, int factor) {
  io::LeafRanges c;
  c.gridDims = (fine.gridDims + factor - 1) / factor;
  const std::size_t n = static_cast<std::size_t>(c.gridDims.x) * c.gridDims.y * c.gridDims.z;
  c.minValue.assign(n, 1.0f);
  c.maxValue.assign(n, 0.0f);
  const glm::ivec3 f = fine.gridDims;
  std::size_t i = 0;
  for (int z = 0; z < f.z; ++z)
    for (int y = 0; y < f.y; ++y)
      for (int x = 0; x < f.x; ++x, ++i) {
        const std::size_t j =
            (static_cast<std::size_t>(z / factor) * c.gridDims.y + y / factor) * c.gridDims.x +
            x / factor;
        c.minValue[j] = std::min(c.minValue[j], fine.minValue[i]);
        c.maxValue[j] = std::max(c.maxValue[j], fine.maxValue[i]);
      }
  return c;
}

struct FileCase {
  std::filesystem::path path;
  double lo = 0.1, hi = 1.0;
};

struct Row {
  std::string volume;
  int size = 0, leaf = 0;
  std::size_t leaves = 0, active = 0, cubes = 0, runs = 0;
  double tfMs = 0, cubesMs = 0, runsMs = 0, bvhRunsMs = 0, bvhLeavesMs = 0;
  int bvhRunsDepth = 0;
};

}  // namespace

int main(int argc, char** argv) {
  int strandsSize = 1024, blobSize = 2048, repeats = 3, maxCube = 16;
  std::vector<int> leafSizes{8, 16, 32, 64, 128};
  std::string out = "out/bench/bvh";
  std::vector<FileCase> files;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--strands") {
      strandsSize = std::stoi(argv[i + 1]);
    } else if (a == "--blob") {
      blobSize = std::stoi(argv[i + 1]);
    } else if (a == "--repeats") {
      repeats = std::stoi(argv[i + 1]);
    } else if (a == "--max-cube") {
      maxCube = std::stoi(argv[i + 1]);
    } else if (a == "--file") {
      // PATH or PATH:LO,HI (the visible window of the normalised value range).
      std::string spec = argv[i + 1];
      FileCase fc;
      if (const auto colon = spec.rfind(':');
          colon != std::string::npos && spec.find(',', colon) != std::string::npos) {
        std::sscanf(spec.c_str() + colon + 1, "%lf,%lf", &fc.lo, &fc.hi);
        spec = spec.substr(0, colon);
      }
      fc.path = spec;
      files.push_back(fc);
    } else if (a == "--out") {
      out = argv[i + 1];
    } else if (a == "--leaves") {
      leafSizes.clear();
      std::stringstream ss(argv[i + 1]);
      for (std::string t; std::getline(ss, t, ',');) leafSizes.push_back(std::stoi(t));
    } else {
      std::cerr << "usage: voxflow_bvh_bench [--strands N] [--blob N] [--leaves 8,16,...] "
                   "[--max-cube C] [--file PATH[:LO,HI] ...] [--repeats R] [--out DIR]\n";
      return 2;
    }
  }
  std::sort(leafSizes.begin(), leafSizes.end());
  // What a user shows of each: the strands above a faint level, the blob's denser half.
  const TransferFunction strandsTf(
      {{0.0, {1, 1, 1, 0}}, {0.2, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0.5}}});
  const TransferFunction blobTf({{0.0, {1, 1, 1, 0}}, {0.45, {1, 1, 1, 0}}, {0.8, {1, 1, 1, 0.6}}});
  std::printf("voxflow_bvh_bench: strands %d^3, blob %d^3, leaves", strandsSize, blobSize);
  for (int l : leafSizes) std::printf(" %d", l);
  std::printf("; greedy cubes up to %d; %u threads; median of %d\n", maxCube,
              std::thread::hardware_concurrency(), repeats);
  std::vector<Row> rows;
  // One row per leaf size: the TF test, both clusterings and the BVH builds over `stats`.
  auto measure = [&](const std::string& name, int size, int leaf, const TransferFunction& tf,
                     const std::shared_ptr<const ess::BrickStatistics>& stats) {
    const auto contributes = ess::contributesMask(tf, stats->bins);
    std::vector<std::uint8_t> active;
    Row r;
    r.volume = name;
    r.size = size;
    r.leaf = leaf;
    r.tfMs = medianMs(repeats, [&] { ess::activeBricks(*stats, contributes, active); });
    bvh::ClusterStatistics cs;
    std::vector<bvh::CellBox> runs, cubes;
    r.runsMs = medianMs(repeats, [&] { runs = bvh::clusterRuns(stats->gridDims, active, &cs); });
    r.leaves = cs.cells;
    r.active = cs.activeCells;
    r.runs = runs.size();
    r.cubesMs =
        timeMs([&] { cubes = bvh::clusterGreedyCubes(stats->gridDims, active, nullptr, maxCube); });
    r.cubes = cubes.size();
    bvh::Bvh tree;
    r.bvhRunsMs = medianMs(repeats, [&] { tree = bvh::buildBvh(runs); });
    r.bvhRunsDepth = tree.depth;
    if (r.active <= 4'000'000) {
      std::vector<bvh::CellBox> perLeaf = bvh::boxPerCell(stats->gridDims, active);
      r.bvhLeavesMs = medianMs(repeats, [&] { tree = bvh::buildBvh(perLeaf); });
    }
    rows.push_back(r);
    std::printf(
        "  leaf %3d: %9zu leaves, %8zu active (%.1f%%); TF test %6.2f ms; greedy cubes %7zu "
        "boxes (%.1f%% of active) in %8.1f ms; runs %7zu boxes (%.1f%%) in %6.1f ms (%.0fx "
        "faster); BVH over runs %6.2f ms (depth %d), over leaves %7.1f ms\n",
        leaf, r.leaves, r.active, 100.0 * r.active / std::max<std::size_t>(r.leaves, 1), r.tfMs,
        r.cubes, 100.0 * r.cubes / std::max<std::size_t>(r.active, 1), r.cubesMs, r.runs,
        100.0 * r.runs / std::max<std::size_t>(r.active, 1), r.runsMs,
        r.cubesMs / std::max(r.runsMs, 1e-3), r.bvhRunsMs, r.bvhRunsDepth, r.bvhLeavesMs);
    std::fflush(stdout);
  };
  for (const auto& [name, gen, size, tf] :
       {std::tuple{"strands", io::VolumeGenerator::Strands, strandsSize, strandsTf},
        std::tuple{"blob", io::VolumeGenerator::Blob, blobSize, blobTf}}) {
    if (size <= 0) continue;
    const glm::ivec3 dims(size);
    io::LeafRanges finest;
    const double rangesMs =
        timeMs([&] { finest = io::generatorLeafRanges(gen, dims, leafSizes[0]); });
    std::printf("%s %d^3: leaf ranges at %d^3 in %.0f ms\n", name, size, leafSizes[0], rangesMs);
    std::fflush(stdout);
    for (int leaf : leafSizes) {
      const io::LeafRanges ranges =
          leaf == leafSizes[0] ? finest : coarsen(finest, leaf / leafSizes[0]);
      measure(name, size, leaf, tf,
              ess::statisticsFromRanges(dims, leaf, ranges.minValue, ranges.maxValue));
    }
  }
  // Real volumes: their own voxels (or a sparse file's block ranges), values in the window
  // [lo, hi] of the normalised range visible.
  for (const FileCase& fc : files) {
    const auto volume = io::readVolume(fc.path);
    const glm::ivec3 d = volume->dimensions();
    const TransferFunction tf({{0.0, {1, 1, 1, 0}},
                               {std::max(0.0, fc.lo - 1e-3), {1, 1, 1, 0}},
                               {fc.lo, {1, 1, 1, 0.5}},
                               {fc.hi, {1, 1, 1, 0.5}},
                               {std::min(1.0, fc.hi + 1e-3), {1, 1, 1, 0}}});
    const std::string name = fc.path.stem().string();
    std::printf("%s (%dx%dx%d), visible [%.3f, %.3f] of the value range\n", name.c_str(), d.x, d.y,
                d.z, fc.lo, fc.hi);
    for (int leaf : leafSizes) {
      auto stats = ess::statisticsFromBlockRanges(*volume, leaf);
      if (!stats) stats = ess::computeBrickStatistics(*volume, leaf);
      measure(name, std::max({d.x, d.y, d.z}), leaf, tf, stats);
    }
  }
  // The build-time target: 100 k boxes (active leaves of a random mask, unclustered).
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(100) * 100 * 100);
  std::uint32_t s = 7;
  for (auto& a : mask) {
    s = s * 1664525u + 1013904223u;
    a = (s >> 8) % 10 == 0;
  }
  auto boxes = bvh::boxPerCell({100, 100, 100}, mask);
  // All three axes (the default) against the widest only, alternating, and the collapse into
  // nodes of four that the ray caster's frontier traversal reads.
  bvh::Bvh tree;
  bvh::BvhBuildOptions widestOnly;
  widestOnly.allAxes = false;
  std::vector<double> allAxesMs, widestMs, collapseMs;
  int widestDepth = 0;
  for (int i = 0; i < std::max(repeats, 9); ++i) {
    allAxesMs.push_back(timeMs([&] { tree = bvh::buildBvh(boxes); }));
    widestMs.push_back(timeMs([&] { widestDepth = bvh::buildBvh(boxes, widestOnly).depth; }));
    collapseMs.push_back(timeMs([&] { (void)bvh::collapseBvh(tree, 4); }));
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double ms100k = median(allAxesMs);
  const double min100k = *std::min_element(allAxesMs.begin(), allAxesMs.end());
  const double widest100k = median(widestMs);
  const double collapse100k = median(collapseMs);
  std::printf(
      "BVH build over %zu boxes: median %.2f ms, fastest %.2f ms (target 20 ms), %zu "
      "nodes, depth %d; widest axis only %.2f ms (depth %d); collapse into nodes of 4 %.2f ms\n",
      boxes.size(), ms100k, min100k, tree.nodes.size(), tree.depth, widest100k, widestDepth,
      collapse100k);

  std::filesystem::create_directories(out);
  std::ofstream csv(std::filesystem::path(out) / "bvh_bench.csv");
  csv << "volume,size,leaf,leaves,active,tf_test_ms,greedy_boxes,greedy_ms,runs_boxes,runs_ms,"
         "bvh_runs_ms,bvh_runs_depth,bvh_leaves_ms\n";
  std::ofstream json(std::filesystem::path(out) / "bvh_bench.json");
  json << "{\n  \"config\": {\"strands\": " << strandsSize << ", \"blob\": " << blobSize
       << ", \"max_cube\": " << maxCube << ", \"repeats\": " << repeats
       << ", \"threads\": " << std::thread::hardware_concurrency()
       << "},\n  \"bvh_100k\": {\"boxes\": " << boxes.size() << ", \"median_ms\": " << ms100k
       << ", \"min_ms\": " << min100k << ", \"widest_axis_only_ms\": " << widest100k
       << ", \"collapse_width4_ms\": " << collapse100k << "},\n  \"rows\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    csv << r.volume << ',' << r.size << ',' << r.leaf << ',' << r.leaves << ',' << r.active << ','
        << r.tfMs << ',' << r.cubes << ',' << r.cubesMs << ',' << r.runs << ',' << r.runsMs << ','
        << r.bvhRunsMs << ',' << r.bvhRunsDepth << ',' << r.bvhLeavesMs << '\n';
    json << "    {\"volume\": \"" << r.volume << "\", \"size\": " << r.size
         << ", \"leaf\": " << r.leaf << ", \"leaves\": " << r.leaves << ", \"active\": " << r.active
         << ", \"tf_test_ms\": " << r.tfMs << ", \"greedy_boxes\": " << r.cubes
         << ", \"greedy_ms\": " << r.cubesMs << ", \"runs_boxes\": " << r.runs
         << ", \"runs_ms\": " << r.runsMs << ", \"bvh_runs_ms\": " << r.bvhRunsMs
         << ", \"bvh_leaves_ms\": " << r.bvhLeavesMs << "}" << (i + 1 < rows.size() ? ",\n" : "\n");
  }
  json << "  ]\n}\n";
  std::printf("wrote %s/bvh_bench.csv and bvh_bench.json\n", out.c_str());
  return 0;
}

// ESS info benchmarks (issue: empty-space skipping):
//  - voxel-pass throughput of computeBrickStatistics (GB/s) for u8, u16 and f32 volumes of the
//    thin-strand (mostly empty) and dense-blob generators;
//  - active-flag update after a transfer-function change for large brick grids (the thesis's
//    "T_tf", Table 6.1: 7.48 ms for 2 M bricks, 27.7 ms for 16 M).
// Writes CSV and JSON to the output folder (default out/bench/ess) and prints a table.
//
//   voxflow_ess_bench [--size N] [--brick B] [--repeats R] [--out DIR]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;

namespace {
double medianMs(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  int size = 512, brick = 32, repeats = 3;
  std::string out = "out/bench/ess";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--size")
      size = std::stoi(argv[i + 1]);
    else if (a == "--brick")
      brick = std::stoi(argv[i + 1]);
    else if (a == "--repeats")
      repeats = std::stoi(argv[i + 1]);
    else if (a == "--out")
      out = argv[i + 1];
    else {
      std::cerr << "usage: voxflow_ess_bench [--size N] [--brick B] [--repeats R] [--out DIR]\n";
      return 2;
    }
  }
  std::filesystem::create_directories(out);
  std::ofstream csv(std::filesystem::path(out) / "ess_bench.csv");
  std::ofstream json(std::filesystem::path(out) / "ess_bench.json");
  csv << "measure,format,size,brick,bricks,median_ms,gb_per_s\n";
  json << "{\n  \"config\": {\"size\": " << size << ", \"brick\": " << brick
       << ", \"repeats\": " << repeats << ", \"threads\": " << std::thread::hardware_concurrency()
       << "},\n  \"results\": [\n";
  std::printf("voxel pass: %d^3, brick %d, %d repeats, %u threads\n", size, brick, repeats,
              std::thread::hardware_concurrency());
  bool firstRow = true;
  auto row = [&](const std::string& measure, const std::string& fmt, std::size_t bricks, double ms,
                 double gbs) {
    csv << measure << "," << fmt << "," << size << "," << brick << "," << bricks << "," << ms << ","
        << gbs << "\n";
    json << (firstRow ? "" : ",\n") << "    {\"measure\": \"" << measure << "\", \"format\": \""
         << fmt << "\", \"bricks\": " << bricks << ", \"median_ms\": " << ms
         << ", \"gb_per_s\": " << gbs << "}";
    firstRow = false;
  };
  for (io::VolumeGenerator g : {io::VolumeGenerator::Strands, io::VolumeGenerator::Blob})
    for (VoxelFormat f : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::F32}) {
      std::fprintf(stderr, "generating %s %s...\n", io::toString(g).c_str(), toString(f).c_str());
      auto vol = io::generateVolume(g, glm::ivec3(size), f, 1);
      std::shared_ptr<const ess::BrickStatistics> s;
      const double ms = medianMs(repeats, [&] { s = ess::computeBrickStatistics(*vol, brick); });
      const double gbs = static_cast<double>(vol->byteSize()) / (ms * 1e-3) / 1e9;
      std::printf("  %-8s %-4s %8.1f ms  %6.2f GB/s  (%zu bricks)\n", io::toString(g).c_str(),
                  toString(f).c_str(), ms, gbs, s->brickCount());
      row("voxel_pass_" + io::toString(g), toString(f), s->brickCount(), ms, gbs);
    }
  // Active flags after a TF change, on synthetic statistics (no voxels needed).
  std::printf("active flags after a transfer-function change:\n");
  const TransferFunction tf(
      {{0.0, {1, 1, 1, 0}}, {0.3, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0.5}}, {1.0, {1, 1, 1, 0}}});
  for (int grid : {128, 256}) {
    ess::BrickStatistics s;
    s.gridDims = glm::ivec3(grid);
    s.bins = 64;
    s.wordsPerBrick = 1;
    const std::size_t n = static_cast<std::size_t>(grid) * grid * grid;
    s.minValue.assign(n, 0.0f);
    s.maxValue.assign(n, 1.0f);
    s.masks.resize(n);
    std::uint64_t x = 88172645463325252ULL;
    for (auto& m : s.masks) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      m = (x & 7) == 0 ? x : 1;  // ~1 in 8 bricks with mixed values, the rest empty
    }
    ess::buildCoarseMasks(s);
    std::size_t active = 0;
    // A fresh output per change (what an immutable BrickInfo gets) and a reused one.
    const double ms = medianMs(std::max(repeats, 5), [&] {
      const auto flags = ess::activeBricks(s, ess::contributesMask(tf, 64));
      active = static_cast<std::size_t>(std::count(flags.begin(), flags.end(), 1));
    });
    std::vector<std::uint8_t> reused;
    ess::activeBricks(s, ess::contributesMask(tf, 64), reused);
    const double msReused = medianMs(
        std::max(repeats, 5), [&] { ess::activeBricks(s, ess::contributesMask(tf, 64), reused); });
    const double thesis = grid == 128 ? 7.48 : 27.7;
    std::printf(
        "  %9zu bricks: %7.2f ms fresh, %7.2f ms reused (%zu active); thesis %.2f ms -> %.1fx / "
        "%.1fx\n",
        n, ms, msReused, active, thesis, thesis / ms, thesis / msReused);
    row("tf_update_fresh", "-", n, ms, 0.0);
    row("tf_update_reused", "-", n, msReused, 0.0);
  }
  json << "\n  ]\n}\n";
  std::printf("wrote %s/ess_bench.csv and .json\n", out.c_str());
  return 0;
}

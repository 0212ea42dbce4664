#pragma once
// Helpers the reader tests share (io, vtk and vdb suites; header-only, no CLI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/io/region_reading.hpp"

namespace voxflow::test {

// Sets the memory budget for one test and restores it (the CLI's --max-memory is global).
class BudgetScope {
 public:
  explicit BudgetScope(std::uint64_t bytes) : old_(memoryBudget()) { setMemoryBudget(bytes); }
  ~BudgetScope() { setMemoryBudget(old_); }

 private:
  std::uint64_t old_;
};

// A scratch folder under the system's temporary folder (created, kept between runs).
inline std::filesystem::path scratchDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("voxflow_" + name);
  std::filesystem::create_directories(d);
  return d;
}

// Writes the first `fraction` of `whole`'s bytes to `part` (a truncated file).
inline void writeTruncated(const std::filesystem::path& whole, const std::filesystem::path& part,
                           double fraction) {
  std::ifstream in(whole, std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(part, std::ios::binary)
      << all.substr(0, static_cast<std::size_t>(static_cast<double>(all.size()) * fraction));
}

// `read(file)` throws voxflow::Error whose message names the file (and holds `alsoSays`).
inline void expectReadErrorNamingTheFile(
    const std::function<void(const std::filesystem::path&)>& read,
    const std::filesystem::path& file, const std::string& alsoSays = "") {
  try {
    read(file);
    ADD_FAILURE() << file << " was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
    if (!alsoSays.empty()) {
      EXPECT_NE(std::string(e.what()).find(alsoSays), std::string::npos) << e.what();
    }
  }
}

// Reads `file` whole and on demand (io::ReadOptions::onDemand). A file that stores plain voxels
// must come on demand with the same geometry and format, every box of it equal to the whole
// read's (infinite f32 voxels as NaN), only the boxes asked for read (bytesReadOnDemand), and
// its ranges from block layers merged in two halves equal to what computeRanges finds, every
// voxel inside its block's range; any other file comes whole.
void expectOnDemandEqualsWhole(const std::filesystem::path& file, bool plain = true);

// The ranges of `volume` from the two halves of its layers of 8-voxel blocks, each summarised on
// its own and merged as the ranks merge them (DistributedRender::combineRanges).
inline io::RangeSummary summaryInTwoHalves(const Volume& volume) {
  const int layers = (volume.dimensions().z + 7) / 8;
  io::RangeSummary s = io::summariseBlockLayers(volume, 8, 0, layers / 2);
  const io::RangeSummary back = io::summariseBlockLayers(volume, 8, layers / 2, layers);
  for (std::size_t i = 0; i < s.blocks.minValue.size(); ++i) {
    s.blocks.minValue[i] = std::min(s.blocks.minValue[i], back.blocks.minValue[i]);
    s.blocks.maxValue[i] = std::max(s.blocks.maxValue[i], back.blocks.maxValue[i]);
  }
  s.min = std::min(s.min, back.min);
  s.max = std::max(s.max, back.max);
  s.nonFinite += back.nonFinite;
  return s;
}

// Checks a densified level-set sphere: every voxel within two voxels of the surface holds its
// signed distance (to half a voxel); returns how many were checked.
inline int expectSignedDistanceSphere(const Volume& v, const glm::dvec3& centre, double radius,
                                      double voxel) {
  const glm::ivec3 n = v.dimensions();
  const auto* values = reinterpret_cast<const float*>(v.data());
  int band = 0;
  for (int z = 0; z < n.z; ++z) {
    for (int y = 0; y < n.y; ++y) {
      for (int x = 0; x < n.x; ++x) {
        const glm::dvec3 t = (glm::dvec3(x, y, z) + 0.5) / glm::dvec3(n);
        const glm::dvec3 p(v.textureToWorld() * glm::dvec4(t, 1.0));
        const double d = glm::length(p - centre) - radius;
        if (std::abs(d) >= 2 * voxel) continue;
        ++band;
        const float value = values[(std::size_t(z) * n.y + y) * n.x + x];
        if (std::abs(value - d) > 0.5 * voxel) {
          ADD_FAILURE() << "voxel " << x << " " << y << " " << z << ": " << value
                        << ", signed distance " << d;
          return band;
        }
      }
    }
  }
  return band;
}

}  // namespace voxflow::test

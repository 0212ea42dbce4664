// NanoVDB (.nvdb) reading: geometry from the grid's map, the narrow band's signed distances, the
// block ranges from leaves and tiles, conservative ESS statistics from them, and clear errors.
#if __has_include(<nanovdb/NanoVDB.h>)
#include <gtest/gtest.h>
#include <nanovdb/util/GridBuilder.h>
#include <nanovdb/util/IO.h>
#include <nanovdb/util/Primitives.h>

#include <filesystem>
#include <fstream>

#include "reader_test_util.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
namespace fs = std::filesystem;

namespace {
fs::path tempDir() {
  return test::scratchDir("nanovdb_test");
}
}  // namespace

TEST(NanoVdbReader, ReadsALevelSetSphereWithItsGeometryAndBlockRanges) {
  const double voxel = 0.5, radius = 16.0;
  const nanovdb::Vec3f centre(1.0f, 2.0f, -3.0f);
  auto handle =
      nanovdb::createLevelSetSphere<float>(static_cast<float>(radius), centre, voxel, 3.0);
  const auto* grid = handle.grid<float>();
  ASSERT_NE(grid, nullptr);
  for (auto codec : {nanovdb::io::Codec::NONE, nanovdb::io::Codec::ZIP}) {
    const fs::path file = tempDir() / (codec == nanovdb::io::Codec::ZIP ? "zip.nvdb" : "raw.nvdb");
    nanovdb::io::writeGrid(file.string(), handle, codec);
    auto v = io::readVolume(file);
    ASSERT_EQ(v->format(), VoxelFormat::F32);
    EXPECT_EQ(v->dimensions() % 8, glm::ivec3(0));
    EXPECT_NEAR(v->spacing().x, voxel, 1e-12);
    // Inside the narrow band every voxel holds its signed distance to the sphere (within the
    // level set's discretisation); deep inside, the tiles' -background.
    const float background = grid->tree().background();
    const glm::ivec3 n = v->dimensions();
    const auto* values = reinterpret_cast<const float*>(v->data());
    const int band =
        test::expectSignedDistanceSphere(*v, {centre[0], centre[1], centre[2]}, radius, voxel);
    const glm::dvec3 c(centre[0], centre[1], centre[2]);
    for (int z = 0; z < n.z; ++z) {
      for (int y = 0; y < n.y; ++y) {
        for (int x = 0; x < n.x; ++x) {
          const glm::dvec3 t = (glm::dvec3(x, y, z) + 0.5) / glm::dvec3(n);
          const glm::dvec3 p(v->textureToWorld() * glm::dvec4(t, 1.0));
          if (glm::length(p - c) - radius < -1.5 * background) {
            ASSERT_FLOAT_EQ(values[(std::size_t(z) * n.y + y) * n.x + x], -background);
          }
        }
      }
    }
    EXPECT_GT(band, 1000);
    // Block ranges: one stored block per leaf, every voxel inside its block's range.
    auto blocks = v->representations().get<BlockRanges>();
    ASSERT_NE(blocks, nullptr);
    EXPECT_EQ(blocks->storedBlocks, grid->tree().nodeCount(0));
    EXPECT_EQ(blocks->gridDims * 8, n);
    for (int z = 0; z < n.z; ++z) {
      for (int y = 0; y < n.y; ++y) {
        for (int x = 0; x < n.x; ++x) {
          const std::size_t b =
              (std::size_t(z / 8) * blocks->gridDims.y + y / 8) * blocks->gridDims.x + x / 8;
          const float value = values[(std::size_t(z) * n.y + y) * n.x + x];
          ASSERT_GE(value, blocks->minValue[b]);
          ASSERT_LE(value, blocks->maxValue[b]);
        }
      }
    }
    // ESS statistics from the ranges are conservative: every brick active by its voxels is
    // active by the ranges, and the ranges do not mark everything.
    const TransferFunction tf(
        {{0.0, {1, 1, 1, 0}}, {0.45, {1, 1, 1, 0}}, {0.5, {1, 1, 1, 0.8}}, {0.55, {1, 1, 1, 0}}});
    for (int brick : {8, 16}) {
      auto fromRanges = ess::statisticsFromBlockRanges(*v, brick);
      ASSERT_NE(fromRanges, nullptr);
      auto fromVoxels = ess::computeBrickStatistics(*v, brick);
      const auto mask = ess::contributesMask(tf, 64);
      const auto a = ess::activeBricks(*fromRanges, mask);
      const auto b = ess::activeBricks(*fromVoxels, mask);
      std::size_t activeRanges = 0, activeVoxels = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (b[i]) {
          ASSERT_TRUE(a[i]) << "brick " << i << " of " << brick;
        }
        activeRanges += a[i];
        activeVoxels += b[i];
      }
      EXPECT_GE(activeRanges, activeVoxels);
      EXPECT_LT(activeRanges, a.size());
    }
  }
}

namespace {
std::size_t residentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * 4096;
}
}  // namespace

TEST(NanoVdbReader, AFogVolumeCostsMemoryForItsLeavesOnly) {
  // Two 8^3 cubes of density at opposite corners of a 512^3 box (512 MiB dense) with background
  // 0: only the two leaves' pages are written, the zero tiles stay uncommitted.
  nanovdb::GridBuilder<float> builder(0.0f);
  auto acc = builder.getAccessor();
  for (int base : {0, 504}) {
    for (int z = 0; z < 8; ++z) {
      for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x)
          acc.setValue(nanovdb::Coord(base + x, base + y, base + z), 0.5f + 0.01f * x);
      }
    }
  }
  builder.setGridClass(nanovdb::GridClass::FogVolume);
  const fs::path file = tempDir() / "fog.nvdb";
  nanovdb::io::writeGrid(file.string(), builder.getHandle<>(0.25));
  const std::size_t before = residentBytes();
  auto v = io::readVolume(file);
  const std::size_t grown = residentBytes() - std::min(residentBytes(), before);
  ASSERT_EQ(v->dimensions(), glm::ivec3(512));
  EXPECT_LT(grown, 64u << 20) << "the 512 MiB box was committed";
  EXPECT_EQ(v->dataRange().min, 0.0);
  EXPECT_NEAR(v->dataRange().max, 0.57, 1e-6);
  EXPECT_FLOAT_EQ(static_cast<float>(v->voxelAsDouble(3, 2, 1)), 0.53f);
  EXPECT_FLOAT_EQ(static_cast<float>(v->voxelAsDouble(507, 510, 511)), 0.53f);
  EXPECT_EQ(v->voxelAsDouble(200, 300, 100), 0.0);
  EXPECT_EQ(v->nonFiniteCount(), 0u);
  auto blocks = v->representations().get<BlockRanges>();
  ASSERT_NE(blocks, nullptr);
  EXPECT_EQ(blocks->storedBlocks, 2u);
}

TEST(NanoVdbReader, MalformedAndUnsupportedFilesGiveOneClearError) {
  const fs::path dir = tempDir();
  auto handle = nanovdb::createLevelSetSphere<float>(5.0f);
  nanovdb::io::writeGrid((dir / "whole.nvdb").string(), handle);
  test::writeTruncated(dir / "whole.nvdb", dir / "short.nvdb", 1.0 / 3.0);
  std::ofstream(dir / "text.nvdb") << "not a grid\n";
  auto doubles = nanovdb::createLevelSetSphere<double>(5.0);
  nanovdb::io::writeGrid((dir / "double.nvdb").string(), doubles);
  auto read = [](const fs::path& f) { io::readVolume(f); };
  test::expectReadErrorNamingTheFile(read, dir / "double.nvdb", "float grids");
  for (const char* name : {"short.nvdb", "text.nvdb", "missing.nvdb"}) {
    test::expectReadErrorNamingTheFile(read, dir / name);
  }
}
#endif

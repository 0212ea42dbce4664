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
#include "sparse_on_demand_check.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/region_reading.hpp"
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

namespace {
int floorTo8(int v) {
  return v >= 0 ? v / 8 * 8 : -((-v + 7) / 8 * 8);
}

// Overwrites `bytes` bytes of `file` at `at`.
void patch(const fs::path& file, std::uint64_t at, const void* bytes, std::size_t n) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(at));
  f.write(static_cast<const char*>(bytes), static_cast<std::streamsize>(n));
}
}  // namespace

TEST(NanoVdbReader, AnUncompressedGridIsReadLeafByLeafOnDemand) {
  // A fog sphere: leaves in its shell, tiles of 1 inside, background 0 outside, off the origin.
  auto handle =
      nanovdb::createFogVolumeSphere<float>(20.0f, nanovdb::Vec3f(3.0f, -21.0f, 5.0f), 1.0, 3.0);
  const auto* grid = handle.grid<float>();
  ASSERT_NE(grid, nullptr);
  const fs::path raw = tempDir() / "fog_raw.nvdb", zip = tempDir() / "fog_zip.nvdb";
  nanovdb::io::writeGrid(raw.string(), handle, nanovdb::io::Codec::NONE);
  nanovdb::io::writeGrid(zip.string(), handle, nanovdb::io::Codec::ZIP);
  io::ReadOptions options;
  options.onDemand = true;
  const auto min = grid->indexBBox().min();
  const nanovdb::Coord lo(floorTo8(min[0]), floorTo8(min[1]), floorTo8(min[2]));
  const auto& root = grid->tree().root();
  // Opening reads everything of the grid before its first lower node; a lower node is read the
  // first time a box meets a block under it.
  test::SparseReading reading;
  reading.nodeBytes =
      static_cast<std::uint64_t>(reinterpret_cast<const char*>(grid->tree().getFirstNode<1>()) -
                                 reinterpret_cast<const char*>(grid));
  reading.leafBytes = sizeof(nanovdb::NanoLeaf<float>);
  reading.bytesPerNode = sizeof(nanovdb::NanoLower<float>);
  reading.nodeOf = [&](glm::ivec3 o) -> const void* {
    const nanovdb::Coord ijk = lo.offsetBy(o.x, o.y, o.z);
    const auto* upper = grid->tree().root().probeChild(ijk);
    return upper ? upper->probeChild(ijk) : nullptr;
  };
  test::expectSparseOnDemandEqualsWhole(
      *io::readVolume(raw), *io::readVolume(raw, options), reading,
      [&](glm::ivec3 o) { return root.probeLeaf(lo.offsetBy(o.x, o.y, o.z)) != nullptr; });
  EXPECT_EQ(io::readVolume(raw, options)->regionReader()->describe().find("fog_raw.nvdb"), 1u);
  // A ZIP-coded grid cannot be read in parts: it comes whole.
  EXPECT_FALSE(io::readVolume(zip, options)->readsOnDemand());
}

TEST(NanoVdbReader, DamagedNodesAndLeavesReadOnDemandGiveOneClearError) {
  // The header's checksum covers the grid, tree and root only: the reader checks every node's
  // child offsets when it opens the file, and, reading by leaves, each leaf's origin.
  auto handle = nanovdb::createFogVolumeSphere<float>(12.0f);
  const auto* grid = handle.grid<float>();
  const fs::path good = tempDir() / "good.nvdb";
  nanovdb::io::writeGrid(good.string(), handle, nanovdb::io::Codec::NONE);
  const std::uint64_t gridAt = fs::file_size(good) - grid->gridSize();
  auto offsetOf = [&](const void* p) {
    return gridAt + static_cast<std::uint64_t>(static_cast<const char*>(p) -
                                               reinterpret_cast<const char*>(grid));
  };
  io::ReadOptions options;
  options.onDemand = true;
  auto readAll = [&](const fs::path& f) {
    auto v = io::readVolume(f, options);
    v->voxelsOf(glm::ivec3(0), v->dimensions());
  };
  auto readWhole = [](const fs::path& f) { io::readVolume(f); };
  // A copy of the good file with `value` written at byte `at`.
  auto damagedCopy = [&](const char* name, std::uint64_t at, auto value) {
    const fs::path f = tempDir() / name;
    fs::copy_file(good, f, fs::copy_options::overwrite_existing);
    patch(f, at, &value, sizeof value);
    return f;
  };
  // A leaf that says it lies elsewhere (read by leaves: whole, it is only wrong values).
  // (A leaf on the sphere's shell: the first in memory may lie outside the active box.)
  const auto* leaf = grid->tree().root().probeLeaf(nanovdb::Coord(12, 0, 0));
  ASSERT_NE(leaf, nullptr);
  test::expectReadErrorNamingTheFile(
      readAll,
      damagedCopy("moved_leaf.nvdb", offsetOf(leaf), std::int32_t{leaf->origin()[0] + 800}),
      "says it starts at voxel");
  // Read by leaves and whole, each one error naming the file:
  const auto* lower = grid->tree().getFirstNode<1>();
  std::uint32_t n = 0;
  while (!lower->data()->mChildMask.isOn(n)) ++n;
  const std::vector<std::pair<fs::path, std::string>> damages = {
      // A lower node whose child offset points past the grid. NanoVDB's default checksum covers
      // the header and root only, and its validator does not look at a lower node's child
      // offsets: the whole read followed it out of the grid (a crash) until the reader walked
      // the offsets itself.
      {damagedCopy("wild_child.nvdb", offsetOf(&lower->data()->mTable[n]), std::int64_t{1} << 40),
       "child offset points outside"},
      // A first grid that says it is another grid of its buffer (found by fuzzing): NanoVDB
      // stepped over grids by their sizes past the buffer to find grid 0.
      {damagedCopy("other_index.nvdb", gridAt + offsetof(nanovdb::GridData, mGridIndex),
                   std::uint32_t{3}),
       "says it is grid 3"},
      // A grid type past NanoVDB's table of type names (found by fuzzing): its name was read
      // from beyond the table.
      {damagedCopy("wild_type.nvdb", gridAt + offsetof(nanovdb::GridData, mGridType),
                   std::uint32_t{36}),
       "unknown (36)"}};
  for (const auto& [file, says] : damages) {
    test::expectReadErrorNamingTheFile(readAll, file, says);
    test::expectReadErrorNamingTheFile(readWhole, file, says);
  }
}
#endif

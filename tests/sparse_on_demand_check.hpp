#pragma once
// A sparse grid (NanoVDB or OpenVDB) read on demand against the same file read whole: what both
// readers' tests check (ReadOptions::onDemand, docs/distributed.md "Each rank reads its piece").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "reader_test_util.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/io/region_reading.hpp"

namespace voxflow::test {

// How a reader read on demand counts what it took from the file.
struct SparseReading {
  std::uint64_t nodeBytes = 0;    // read when opened
  std::uint64_t leafBytes = 0;    // read for each leaf a box meets
  bool leavesStayLoaded = false;  // a leaf is read once (OpenVDB's delayed loading), not per box
  // Nodes read once, the first time a box meets a block under one (NanoVDB's lower nodes): the
  // node over a block (an identity; null where none), and its bytes.
  std::function<const void*(glm::ivec3)> nodeOf;
  std::uint64_t bytesPerNode = 0;
};

// `whole` and `part` are the file read whole and on demand. Checks the geometry; that every box
// (inside one leaf, across leaves, one voxel, clamped, a layer) equals the whole read's; that
// opening read only the nodes and each box then read the leaves it meets and nothing for tiles
// (`storesLeaf(origin)`: whether a leaf stores the 8^3 block at `origin`, in the volume's voxels);
// and that ranges and block ranges from block layers in two halves, merged as the ranks merge
// them, equal the whole read's (from the leaves and tiles).
inline void expectSparseOnDemandEqualsWhole(const Volume& whole, const Volume& part,
                                            const SparseReading& reading,
                                            const std::function<bool(glm::ivec3)>& storesLeaf) {
  ASSERT_TRUE(part.readsOnDemand());
  ASSERT_NE(part.regionReader(), nullptr);
  EXPECT_EQ(part.dimensions(), whole.dimensions());
  EXPECT_EQ(part.format(), VoxelFormat::F32);
  EXPECT_EQ(part.spacing(), whole.spacing());
  EXPECT_EQ(part.modelMatrix(), whole.modelMatrix());
  const glm::ivec3 d = whole.dimensions();
  EXPECT_EQ(part.bytesReadOnDemand(), reading.nodeBytes) << "opening read more than the nodes";
  std::set<std::tuple<int, int, int>> loaded;
  std::set<const void*> nodesRead;
  std::uint64_t nodesMet = 0;
  // The leaves a box reads (those not loaded before, where leaves stay loaded), and the nodes
  // it reads first (counted in nodesMet).
  auto leavesMet = [&](glm::ivec3 lo, glm::ivec3 hi) {
    lo = glm::max(lo, glm::ivec3(0));
    hi = glm::min(hi, d);
    std::uint64_t n = 0;
    for (int z = lo.z / 8 * 8; z < hi.z; z += 8) {
      for (int y = lo.y / 8 * 8; y < hi.y; y += 8) {
        for (int x = lo.x / 8 * 8; x < hi.x; x += 8) {
          if (reading.nodeOf) {
            const void* node = reading.nodeOf({x, y, z});
            nodesMet += node && nodesRead.insert(node).second ? 1 : 0;
          }
          if (!storesLeaf({x, y, z})) continue;
          n += !reading.leavesStayLoaded || loaded.insert({x, y, z}).second ? 1 : 0;
        }
      }
    }
    return n;
  };
  auto same = [](const std::vector<std::byte>& a, const std::vector<std::byte>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); i += 4) {
      float x, y;
      std::memcpy(&x, a.data() + i, 4);
      std::memcpy(&y, b.data() + i, 4);
      if (std::isinf(y)) y = std::numeric_limits<float>::quiet_NaN();  // read as NaN
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
    }
    return true;
  };
  const std::vector<std::pair<glm::ivec3, glm::ivec3>> boxes = {
      {d / 2 / 8 * 8 + 1, d / 2 / 8 * 8 + 5},
      {d / 3, d - d / 4},
      {glm::ivec3(d.x - 1, 0, d.z - 1), d},
      {glm::ivec3(-5, 1, 1), glm::ivec3(9, 12, d.z + 7)},
      {glm::ivec3(0, 0, d.z / 2), glm::ivec3(d.x, d.y, d.z / 2 + 8)}};
  std::uint64_t expected = reading.nodeBytes;
  std::uint64_t leaves = 0;
  for (const auto& [lo, hi] : boxes) {
    SCOPED_TRACE(::testing::Message() << "box [" << lo.x << " " << lo.y << " " << lo.z << ", "
                                      << hi.x << " " << hi.y << " " << hi.z << ")");
    EXPECT_TRUE(same(part.voxelsOf(lo, hi), whole.voxelsOf(lo, hi)));
    const std::uint64_t nodesBefore = nodesMet;
    const std::uint64_t met = leavesMet(lo, hi);
    expected += met * reading.leafBytes + (nodesMet - nodesBefore) * reading.bytesPerNode;
    leaves += met;
    EXPECT_EQ(part.bytesReadOnDemand(), expected)
        << "the leaves (and nodes) the box meets, and no more";
  }
  EXPECT_GT(leaves, 0u) << "the boxes met no leaf: a test that cannot fail";
  // Ranges from two halves of the block layers.
  const io::RangeSummary s = summaryInTwoHalves(part);
  const auto wholeBlocks = whole.representations().get<BlockRanges>();
  ASSERT_NE(wholeBlocks, nullptr);
  EXPECT_EQ(s.blocks.gridDims, wholeBlocks->gridDims);
  EXPECT_EQ(s.blocks.minValue, wholeBlocks->minValue);
  EXPECT_EQ(s.blocks.maxValue, wholeBlocks->maxValue);
  EXPECT_EQ(s.min, whole.dataRange().min);
  EXPECT_EQ(s.max, whole.dataRange().max);
  EXPECT_EQ(s.nonFinite, whole.nonFiniteCount());
  // All of it read at last equals the whole read.
  EXPECT_TRUE(same(part.voxelsOf(glm::ivec3(0), d), whole.voxelsOf(glm::ivec3(0), d)));
}

}  // namespace voxflow::test

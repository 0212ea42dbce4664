// The BVH grid traversal's cell codes (voxflow::bvh::boxCellCodes): a cell in a box names it; a
// cell outside every box names the largest aligned node around it that meets no box, checked
// from the cell outwards against the boxes themselves.
#include <gtest/gtest.h>

#include <random>

#include "voxflow/bvh/cell_codes.hpp"
#include "voxflow/bvh/clustering.hpp"
#include "voxflow/core/error.hpp"

using namespace voxflow;
using namespace voxflow::bvh;

namespace {

std::size_t cellIndex(glm::ivec3 d, glm::ivec3 c) {
  return (static_cast<std::size_t>(c.z) * d.y + c.y) * d.x + c.x;
}

// Whether the node of `level` holding `cell` has a covered cell within the grid.
bool nodeMeetsABox(glm::ivec3 d, const std::vector<std::uint8_t>& covered, glm::ivec3 cell,
                   int level) {
  const glm::ivec3 lo = (cell >> level) << level;
  const glm::ivec3 hi = glm::min(lo + (1 << level), d);
  for (int z = lo.z; z < hi.z; ++z)
    for (int y = lo.y; y < hi.y; ++y)
      for (int x = lo.x; x < hi.x; ++x)
        if (covered[cellIndex(d, {x, y, z})]) return true;
  return false;
}

}  // namespace

TEST(BoxCellCodes, NameEachCellsBoxOrTheLargestEmptyNodeAroundIt) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int emptyAboveLeaf = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const glm::ivec3 d(1 + static_cast<int>(u(rng) * 19), 1 + static_cast<int>(u(rng) * 13),
                       1 + static_cast<int>(u(rng) * 9));
    const double density = trial % 3 == 0 ? 0.02 : u(rng) * 0.6;
    std::vector<std::uint8_t> active(static_cast<std::size_t>(d.x) * d.y * d.z);
    for (auto& a : active) a = u(rng) < density ? 1 : 0;
    const auto boxes = trial % 2 == 0 ? clusterRuns(d, active) : clusterGreedyCubes(d, active);
    const auto codes = boxCellCodes(d, boxes);
    ASSERT_EQ(codes.size(), active.size());
    int levels = 1;
    while ((1 << (levels - 1)) < glm::max(d.x, glm::max(d.y, d.z))) ++levels;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const glm::ivec3 c(x, y, z);
          const std::uint32_t code = codes[cellIndex(d, c)];
          if (active[cellIndex(d, c)]) {
            ASSERT_TRUE(code & kCellInBox) << "trial " << trial;
            const CellBox& b = boxes.at(code & ~kCellInBox);
            ASSERT_TRUE(glm::all(glm::greaterThanEqual(c, b.lo)) &&
                        glm::all(glm::lessThan(c, b.hi)))
                << "the named box does not hold the cell";
            continue;
          }
          ASSERT_FALSE(code & kCellInBox) << "an empty cell names a box";
          const int level = static_cast<int>(code);
          ASSERT_LT(level, levels);
          EXPECT_FALSE(nodeMeetsABox(d, active, c, level)) << "the named node meets a box";
          if (level + 1 < levels) {
            EXPECT_TRUE(nodeMeetsABox(d, active, c, level + 1)) << "a larger empty node exists";
          }
          if (level > 0) ++emptyAboveLeaf;
        }
  }
  EXPECT_GT(emptyAboveLeaf, 1000);  // the test means something only with large empty nodes
}

TEST(BoxCellCodes, RejectBoxesThatOverlapOrLeaveTheGrid) {
  const glm::ivec3 d(4, 4, 4);
  auto expectError = [&](const std::vector<CellBox>& boxes, const char* what) {
    try {
      boxCellCodes(d, boxes);
      FAIL() << "accepted: " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError({{{0, 0, 0}, {2, 2, 2}}, {{1, 1, 1}, {3, 3, 3}}}, "overlaps");
  expectError({{{2, 2, 2}, {5, 3, 3}}}, "outside the grid");
  expectError({{{1, 1, 1}, {1, 2, 2}}}, "empty");
  EXPECT_EQ(boxCellCodes(d, {}).size(), 64u);  // no boxes: every cell in the root's empty node
  EXPECT_EQ(boxCellCodes(d, {})[0], 2u);
}

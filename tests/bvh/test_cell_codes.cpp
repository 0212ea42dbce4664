// The BVH grid traversal's cell codes (voxflow::bvh::boxCellCodes): a cell in a box holds that
// box's bounds; a cell outside every box names the largest aligned node around it that meets no
// box, checked from the cell outwards against the boxes themselves.
#include <gtest/gtest.h>

#include <algorithm>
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

// Whether the cube of cells [cell - r, cell + r] has a covered cell within the grid.
bool cubeMeetsABox(glm::ivec3 d, const std::vector<std::uint8_t>& covered, glm::ivec3 cell, int r) {
  const glm::ivec3 lo = glm::max(cell - r, glm::ivec3(0)), hi = glm::min(cell + r + 1, d);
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
  int emptyAboveLeaf = 0, emptyCubes = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const glm::ivec3 d(1 + static_cast<int>(u(rng) * 19), 1 + static_cast<int>(u(rng) * 13),
                       1 + static_cast<int>(u(rng) * 9));
    const double density = trial % 3 == 0 ? 0.02 : u(rng) * 0.6;
    std::vector<std::uint8_t> active(static_cast<std::size_t>(d.x) * d.y * d.z);
    for (auto& a : active) a = u(rng) < density ? 1 : 0;
    const auto boxes = trial % 2 == 0 ? clusterRuns(d, active) : clusterGreedyCubes(d, active);
    const auto codes = boxCellCodes(d, boxes);
    // Which box holds each cell, from the boxes themselves.
    std::vector<int> owner(active.size(), -1);
    for (std::size_t k = 0; k < boxes.size(); ++k)
      for (int z = boxes[k].lo.z; z < boxes[k].hi.z; ++z)
        for (int y = boxes[k].lo.y; y < boxes[k].hi.y; ++y)
          for (int x = boxes[k].lo.x; x < boxes[k].hi.x; ++x)
            owner[cellIndex(d, {x, y, z})] = static_cast<int>(k);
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
            ASSERT_GE(owner[cellIndex(d, c)], 0);
            ASSERT_EQ(boxOfCellCode(code, c),
                      boxes[static_cast<std::size_t>(owner[cellIndex(d, c)])])
                << "the code does not give the cell's box";
            continue;
          }
          ASSERT_FALSE(code & kCellInBox) << "an empty cell names a box";
          const int level = static_cast<int>(code & ((1u << kEmptyRadiusShift) - 1));
          ASSERT_LT(level, levels);
          // The empty cube around the cell: radius r holds no box, radius r + 1 does.
          const int radius = static_cast<int>(code >> kEmptyRadiusShift);
          EXPECT_FALSE(cubeMeetsABox(d, active, c, radius)) << "the named cube meets a box";
          if (std::count(active.begin(), active.end(), 1) > 0) {
            EXPECT_TRUE(cubeMeetsABox(d, active, c, radius + 1)) << "a larger empty cube exists";
          } else {
            EXPECT_EQ(static_cast<std::uint32_t>(radius), kMaxEmptyRadius);
          }
          if (radius > 0) ++emptyCubes;
          EXPECT_FALSE(nodeMeetsABox(d, active, c, level)) << "the named node meets a box";
          if (level + 1 < levels) {
            EXPECT_TRUE(nodeMeetsABox(d, active, c, level + 1)) << "a larger empty node exists";
          }
          if (level > 0) ++emptyAboveLeaf;
        }
  }
  // The test means something only with large empty nodes and cubes.
  EXPECT_GT(emptyAboveLeaf, 1000);
  EXPECT_GT(emptyCubes, 1000);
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
  const glm::ivec3 wide(kMaxBoxSide + 5, 2, 2);
  try {
    boxCellCodes(wide, {{{0, 0, 0}, wide}});
    FAIL() << "a box longer than a code holds was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("longer than"), std::string::npos) << e.what();
  }
  EXPECT_EQ(boxCellCodes(d, {}).size(), 64u);  // no boxes: every cell in the root's empty node
  // No boxes: every cell in the root's empty node, and its cube as large as a code holds.
  EXPECT_EQ(boxCellCodes(d, {})[0], 2u | kMaxEmptyRadius << kEmptyRadiusShift);
}

// The chessboard distance transform against the distance to every covered cell, on random
// grids sparse and dense.
TEST(BoxCellCodes, ChessboardDistanceIsExact) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const glm::ivec3 d(1 + static_cast<int>(u(rng) * 17), 1 + static_cast<int>(u(rng) * 11),
                       1 + static_cast<int>(u(rng) * 9));
    const double density = trial % 4 == 0 ? 0.005 : u(rng) * 0.3;
    std::vector<std::uint8_t> covered(static_cast<std::size_t>(d.x) * d.y * d.z);
    for (auto& c : covered) c = u(rng) < density ? 1 : 0;
    const auto dist = chessboardDistance(d, covered);
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          std::uint32_t best = 0xffffffffu;
          for (int pz = 0; pz < d.z; ++pz)
            for (int py = 0; py < d.y; ++py)
              for (int px = 0; px < d.x; ++px) {
                if (!covered[cellIndex(d, {px, py, pz})]) continue;
                const glm::ivec3 g = glm::abs(glm::ivec3(px, py, pz) - glm::ivec3(x, y, z));
                best = std::min(best, static_cast<std::uint32_t>(std::max({g.x, g.y, g.z})));
              }
          ASSERT_EQ(dist[cellIndex(d, {x, y, z})], best) << "trial " << trial;
        }
  }
}

// Long boxes are cut into pieces that a code holds, covering the same cells once each, and the
// codes of the pieces give them back cell by cell, up to the longest side a code holds.
TEST(BoxCellCodes, SplitLongBoxesIntoPiecesACodeHolds) {
  const glm::ivec3 d(2 * kMaxBoxSide + 7, kMaxBoxSide, 3);
  const std::vector<CellBox> boxes = {{{0, 0, 0}, {2 * kMaxBoxSide + 7, 5, 1}},
                                      {{3, 5, 0}, {4, kMaxBoxSide, 3}},
                                      {{4, 6, 1}, {kMaxBoxSide + 4, kMaxBoxSide, 3}}};
  const auto pieces = splitBoxes(boxes);
  EXPECT_EQ(pieces.size(), 3u + 1u + 1u);  // 71 cells: 3 pieces; 27 and 32 cells: whole
  std::vector<int> count(static_cast<std::size_t>(d.x) * d.y * d.z, 0);
  for (const CellBox& p : pieces) {
    EXPECT_TRUE(glm::all(glm::lessThanEqual(p.hi - p.lo, glm::ivec3(kMaxBoxSide))));
    EXPECT_TRUE(glm::all(glm::lessThan(p.lo, p.hi)));
    for (int z = p.lo.z; z < p.hi.z; ++z)
      for (int y = p.lo.y; y < p.hi.y; ++y)
        for (int x = p.lo.x; x < p.hi.x; ++x) ++count[cellIndex(d, {x, y, z})];
  }
  for (const CellBox& b : boxes)
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) {
          EXPECT_EQ(count[cellIndex(d, {x, y, z})], 1);
          count[cellIndex(d, {x, y, z})] = 0;
        }
  EXPECT_TRUE(std::all_of(count.begin(), count.end(), [](int c) { return c == 0; }));
  const auto codes = boxCellCodes(d, pieces);
  for (const CellBox& p : pieces)
    for (int z = p.lo.z; z < p.hi.z; ++z)
      for (int y = p.lo.y; y < p.hi.y; ++y)
        for (int x = p.lo.x; x < p.hi.x; ++x) {
          ASSERT_EQ(boxOfCellCode(codes[cellIndex(d, {x, y, z})], {x, y, z}), p);
        }
}

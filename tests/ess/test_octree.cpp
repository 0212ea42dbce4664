#include <gtest/gtest.h>

#include <random>

#include "voxflow/core/error.hpp"
#include "voxflow/ess/octree.hpp"

using namespace voxflow;
using namespace voxflow::ess;

TEST(Octree, LevelsHalveTheGridRoundingUpToOneNode) {
  const OctreeLayout l = octreeLayout({5, 3, 1});
  ASSERT_EQ(l.levels(), 4);
  EXPECT_EQ(l.levelDims[0], glm::ivec3(5, 3, 1));
  EXPECT_EQ(l.levelDims[1], glm::ivec3(3, 2, 1));
  EXPECT_EQ(l.levelDims[2], glm::ivec3(2, 1, 1));
  EXPECT_EQ(l.levelDims[3], glm::ivec3(1, 1, 1));
  EXPECT_EQ(l.levelOffset[1], 15u);
  EXPECT_EQ(l.nodeCount, 15u + 6u + 2u + 1u);
  EXPECT_EQ(octreeLayout({1, 1, 1}).levels(), 1);
  EXPECT_EQ(octreeLayout({1024, 1, 1}).levels(), 11);
  EXPECT_THROW(octreeLayout({0, 4, 4}), Error);
}

TEST(Octree, ANodeIsActiveExactlyWhenABrickBelowItIs) {
  // Random flags on odd grids, sparse and dense: every node against the bricks it covers.
  std::mt19937 rng(5);
  for (const glm::ivec3 g :
       {glm::ivec3(7, 5, 3), glm::ivec3(1, 9, 2), glm::ivec3(16, 16, 16), glm::ivec3(33, 2, 17)}) {
    for (double p : {0.0, 0.01, 0.2, 1.0}) {
      const OctreeLayout l = octreeLayout(g);
      std::vector<std::uint8_t> bricks(static_cast<std::size_t>(g.x) * g.y * g.z);
      std::bernoulli_distribution on(p);
      for (auto& b : bricks) b = on(rng);
      const auto bits = octreeActiveBits(l, bricks);
      for (int lv = 0; lv < l.levels(); ++lv) {
        const glm::ivec3 d = l.levelDims[static_cast<std::size_t>(lv)];
        for (int z = 0; z < d.z; ++z)
          for (int y = 0; y < d.y; ++y)
            for (int x = 0; x < d.x; ++x) {
              bool any = false;
              const glm::ivec3 lo = glm::ivec3(x, y, z) << lv;
              const glm::ivec3 hi = glm::min((glm::ivec3(x, y, z) + 1) << lv, g);
              for (int bz = lo.z; bz < hi.z; ++bz)
                for (int by = lo.y; by < hi.y; ++by)
                  for (int bx = lo.x; bx < hi.x; ++bx)
                    any = any || bricks[(static_cast<std::size_t>(bz) * g.y + by) * g.x + bx];
              ASSERT_EQ(octreeBit(bits, l.index(lv, {x, y, z})), any)
                  << "level " << lv << " node " << x << "," << y << "," << z;
            }
      }
    }
  }
}

TEST(Octree, RejectsFlagsOfAnotherGrid) {
  const OctreeLayout l = octreeLayout({4, 4, 4});
  EXPECT_THROW(octreeActiveBits(l, std::vector<std::uint8_t>(63)), Error);
}

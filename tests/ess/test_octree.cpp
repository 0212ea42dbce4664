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

TEST(Octree, ANodeIsActiveWhenABrickBelowItIsAndMarchedWhenTheyFillIt) {
  // Random flags and brick sizes on odd grids, sparse and dense, at several march shares:
  // every node against the bricks it covers.
  std::mt19937 rng(5);
  for (const glm::ivec3 g :
       {glm::ivec3(7, 5, 3), glm::ivec3(1, 9, 2), glm::ivec3(16, 16, 16), glm::ivec3(33, 2, 17)}) {
    for (double p : {0.0, 0.01, 0.2, 0.7, 1.0}) {
      for (double share : {0.0, 0.3, 0.5, 0.9, 1.0}) {
        const OctreeLayout l = octreeLayout(g);
        const std::size_t count = static_cast<std::size_t>(g.x) * g.y * g.z;
        std::vector<std::uint8_t> bricks(count);
        std::vector<std::uint32_t> voxels(count);
        std::bernoulli_distribution on(p);
        std::uniform_int_distribution<std::uint32_t> size(1, 512);
        for (std::size_t i = 0; i < count; ++i) {
          bricks[i] = on(rng);
          voxels[i] = size(rng);
        }
        const auto flags = octreeNodeFlags(l, bricks, voxels, share);
        ASSERT_EQ(flags.size(), l.nodeCount);
        for (int lv = 0; lv < l.levels(); ++lv) {
          const glm::ivec3 d = l.levelDims[static_cast<std::size_t>(lv)];
          for (int z = 0; z < d.z; ++z)
            for (int y = 0; y < d.y; ++y)
              for (int x = 0; x < d.x; ++x) {
                bool any = false;
                double all = 0.0, active = 0.0;
                const glm::ivec3 lo = glm::ivec3(x, y, z) << lv;
                const glm::ivec3 hi = glm::min((glm::ivec3(x, y, z) + 1) << lv, g);
                for (int bz = lo.z; bz < hi.z; ++bz)
                  for (int by = lo.y; by < hi.y; ++by)
                    for (int bx = lo.x; bx < hi.x; ++bx) {
                      const std::size_t b = (static_cast<std::size_t>(bz) * g.y + by) * g.x + bx;
                      any = any || bricks[b];
                      all += voxels[b];
                      if (bricks[b]) active += voxels[b];
                    }
                OctreeNode want = OctreeNode::Skip;
                if (any) {
                  want = lv == 0 || active > share * all ? OctreeNode::March : OctreeNode::Descend;
                }
                ASSERT_EQ(flags[l.index(lv, {x, y, z})], want)
                    << "level " << lv << " node " << x << "," << y << "," << z << " share "
                    << share;
              }
        }
      }
    }
  }
}

TEST(Octree, RejectsFlagsOfAnotherGrid) {
  const OctreeLayout l = octreeLayout({4, 4, 4});
  EXPECT_THROW(octreeNodeFlags(l, std::vector<std::uint8_t>(63), std::vector<std::uint32_t>(64), 1),
               Error);
  EXPECT_THROW(octreeNodeFlags(l, std::vector<std::uint8_t>(64), std::vector<std::uint32_t>(63), 1),
               Error);
}

TEST(Octree, EachLeafCodeNamesTheLargestNodeAboveItThatIsNotDescendedInto) {
  // Random flags on odd grids: every leaf's code against its ancestors, checked from the leaf
  // upwards: the named node is skipped or marched as the code says, and every node above it
  // is descended into.
  std::mt19937 rng(11);
  for (const glm::ivec3 g :
       {glm::ivec3(7, 5, 3), glm::ivec3(1, 9, 2), glm::ivec3(16, 16, 16), glm::ivec3(33, 2, 17)}) {
    for (double p : {0.0, 0.05, 0.5, 1.0}) {
      for (double share : {0.3, 1.0}) {
        const OctreeLayout l = octreeLayout(g);
        const std::size_t count = static_cast<std::size_t>(g.x) * g.y * g.z;
        std::vector<std::uint8_t> bricks(count);
        std::bernoulli_distribution on(p);
        for (auto& b : bricks) b = on(rng);
        const auto flags =
            octreeNodeFlags(l, bricks, std::vector<std::uint32_t>(count, 512), share);
        const auto codes = octreeLeafCodes(l, flags);
        ASSERT_EQ(codes.size(), count);
        for (int z = 0; z < g.z; ++z)
          for (int y = 0; y < g.y; ++y)
            for (int x = 0; x < g.x; ++x) {
              const glm::ivec3 leaf(x, y, z);
              const std::uint8_t code = codes[l.index(0, leaf)];
              const int level = code & ~kLeafMarched;
              ASSERT_LT(level, l.levels());
              const OctreeNode named = flags[l.index(level, leaf >> level)];
              EXPECT_EQ(named, (code & kLeafMarched) ? OctreeNode::March : OctreeNode::Skip)
                  << "leaf " << x << "," << y << "," << z;
              for (int above = level + 1; above < l.levels(); ++above) {
                EXPECT_EQ(flags[l.index(above, leaf >> above)], OctreeNode::Descend)
                    << "leaf " << x << "," << y << "," << z << " level " << above;
              }
              // A skipped leaf has no active brick under its node.
              if (!(code & kLeafMarched)) {
                const glm::ivec3 lo = (leaf >> level) << level;
                const glm::ivec3 hi = glm::min(lo + (1 << level), g);
                for (int bz = lo.z; bz < hi.z; ++bz)
                  for (int by = lo.y; by < hi.y; ++by)
                    for (int bx = lo.x; bx < hi.x; ++bx)
                      ASSERT_FALSE(bricks[l.index(0, {bx, by, bz})]);
              }
            }
      }
    }
  }
  EXPECT_THROW(octreeLeafCodes(octreeLayout({4, 4, 4}), std::vector<OctreeNode>(3)), Error);
}

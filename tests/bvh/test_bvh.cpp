// The BVH builder: valid trees (every box reachable once, bounds nested) on clustered boxes.
#include <gtest/gtest.h>

#include <random>

#include "voxflow/bvh/bvh.hpp"
#include "voxflow/core/error.hpp"

using namespace voxflow;
using namespace voxflow::bvh;

TEST(Bvh, BuildsValidTreesOverClusteredBoxes) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const glm::ivec3 d(5 + static_cast<int>(rng() % 60), 5 + static_cast<int>(rng() % 40),
                       5 + static_cast<int>(rng() % 50));
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(d.x) * d.y * d.z);
    const unsigned percent = 5 + rng() % 60;
    for (auto& a : mask) a = rng() % 100 < percent;
    auto boxes = trial % 2 ? clusterRuns(d, mask) : boxPerCell(d, mask);
    const std::size_t n = boxes.size();
    BvhBuildOptions options;
    options.maxLeafBoxes = 1 + trial % 4;
    const Bvh bvh = buildBvh(std::move(boxes), options);
    ASSERT_EQ(validateBvh(bvh), "") << "trial " << trial;
    ASSERT_EQ(bvh.boxes.size(), n);
    for (const BvhNode& node : bvh.nodes) EXPECT_LE(node.count, options.maxLeafBoxes);
    EXPECT_LE(bvh.nodes.size(), 2 * n);
    EXPECT_GT(bvh.depth, 0);
  }
}

TEST(Bvh, HandlesNoBoxesAndOneBox) {
  const Bvh none = buildBvh({});
  EXPECT_TRUE(none.nodes.empty());
  EXPECT_EQ(validateBvh(none), "");
  const Bvh one = buildBvh({CellBox{{1, 2, 3}, {4, 5, 6}}});
  ASSERT_EQ(one.nodes.size(), 1u);
  EXPECT_EQ(one.nodes[0].count, 1);
  EXPECT_EQ(one.nodes[0].lo, glm::vec3(1, 2, 3));
  EXPECT_EQ(validateBvh(one), "");
}

TEST(Bvh, ValidationCatchesBrokenTrees) {
  std::vector<CellBox> boxes;
  for (int i = 0; i < 20; ++i) boxes.push_back({{i, 0, 0}, {i + 1, 1, 1}});
  Bvh bvh = buildBvh(boxes);
  ASSERT_EQ(validateBvh(bvh), "");
  Bvh shrunk = bvh;
  shrunk.nodes[0].hi.x -= 1.0f;  // the root no longer contains its children
  EXPECT_NE(validateBvh(shrunk), "");
  Bvh lost = bvh;
  lost.boxes.push_back({{30, 0, 0}, {31, 1, 1}});  // a box no leaf holds
  EXPECT_NE(validateBvh(lost), "");
  EXPECT_THROW(buildBvh(boxes, {0, 16}), Error);
}

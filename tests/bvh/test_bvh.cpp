// The BVH builder: valid trees (every box reachable once, bounds nested) on clustered boxes.
#include <gtest/gtest.h>

#include <algorithm>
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

namespace {
// Every box of `wide` reached from its root, by box index (each must be reached exactly once).
std::vector<int> boxesReached(const WideBvh& wide) {
  std::vector<int> seen(wide.boxes.size(), 0);
  if (wide.children.empty()) return seen;
  std::vector<std::int32_t> stack{0};
  while (!stack.empty()) {
    const auto base = static_cast<std::size_t>(stack.back()) * static_cast<std::size_t>(wide.width);
    stack.pop_back();
    for (std::int32_t k = 0; k < wide.children[base].siblings; ++k) {
      const WideChild& c = wide.children[base + static_cast<std::size_t>(k)];
      if (c.code < 0) {
        ++seen[static_cast<std::size_t>(~c.code)];
      } else {
        stack.push_back(c.code);
      }
    }
  }
  return seen;
}
}  // namespace

TEST(Bvh, CollapsesIntoValidWideTreesOfEveryWidth) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 24; ++trial) {
    const glm::ivec3 d(4 + static_cast<int>(rng() % 50), 4 + static_cast<int>(rng() % 40),
                       4 + static_cast<int>(rng() % 30));
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(d.x) * d.y * d.z);
    const unsigned percent = 3 + rng() % 50;
    for (auto& a : mask) a = rng() % 100 < percent;
    const auto boxes = trial % 2 ? clusterRuns(d, mask) : boxPerCell(d, mask);
    for (int width : {2, 3, 4, 8}) {
      BvhBuildOptions options;
      options.maxLeafBoxes = 1 + static_cast<int>(rng() % static_cast<unsigned>(width));
      const Bvh binary = buildBvh(boxes, options);
      const WideBvh wide = collapseBvh(binary, width);
      ASSERT_EQ(validateWideBvh(wide), "") << "trial " << trial << ", width " << width;
      const std::vector<int> seen = boxesReached(wide);
      EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
      // Collapsing opens nodes until they are full: at most as many nodes as a binary tree
      // over the same boxes needs inner nodes, and never deeper than it.
      EXPECT_LE(wide.nodeCount(), std::max<std::size_t>(binary.boxes.size(), 1));
      EXPECT_LE(wide.depth, binary.depth);
      if (width >= 4 && binary.boxes.size() > 64) {
        EXPECT_LT(wide.depth, binary.depth);
      }
    }
  }
}

TEST(Bvh, WideTreesOfNoBoxesAndOneBox) {
  const WideBvh none = collapseBvh(buildBvh({}), 4);
  EXPECT_TRUE(none.children.empty());
  EXPECT_EQ(validateWideBvh(none), "");
  const WideBvh one = collapseBvh(buildBvh({CellBox{{1, 2, 3}, {4, 5, 6}}}), 4);
  ASSERT_EQ(one.nodeCount(), 1u);
  EXPECT_EQ(one.children[0].siblings, 1);
  EXPECT_EQ(one.children[0].code, ~0);
  EXPECT_EQ(one.children[0].hi, glm::vec3(4, 5, 6));
  EXPECT_EQ(validateWideBvh(one), "");
}

TEST(Bvh, WideValidationCatchesBrokenTrees) {
  std::vector<CellBox> boxes;
  for (int i = 0; i < 40; ++i) boxes.push_back({{i, i % 3, 0}, {i + 1, i % 3 + 1, 1}});
  const WideBvh wide = collapseBvh(buildBvh(boxes), 4);
  ASSERT_EQ(validateWideBvh(wide), "");
  ASSERT_GT(wide.nodeCount(), 1u);
  auto firstNodeChild = [&](const WideBvh& w) {
    for (std::size_t i = 0; i < w.children.size(); ++i) {
      if (w.children[i].code > 0 && i < static_cast<std::size_t>(w.width)) return i;
    }
    return std::size_t{0};
  };
  WideBvh shrunk = wide;
  shrunk.children[firstNodeChild(shrunk)].hi.x = -1.0f;  // no longer holds its node's children
  EXPECT_NE(validateWideBvh(shrunk), "");
  WideBvh moved = wide;
  for (WideChild& c : moved.children) {
    if (c.code < 0) {
      c.lo.y += 0.5f;  // a box child whose bounds are not its box's
      break;
    }
  }
  EXPECT_NE(validateWideBvh(moved), "");
  WideBvh lost = wide;
  lost.boxes.push_back({{50, 0, 0}, {51, 1, 1}});  // a box no node holds
  EXPECT_NE(validateWideBvh(lost), "");
  WideBvh twice = wide;
  for (WideChild& c : twice.children) {
    if (c.code < 0 && c.code != ~0) {
      c.code = ~0;  // box 0 a child twice, another box none
      c.lo = glm::vec3(boxes[0].lo);
      break;
    }
  }
  EXPECT_NE(validateWideBvh(twice), "");
  EXPECT_THROW(collapseBvh(buildBvh(boxes), 1), Error);
  EXPECT_THROW(collapseBvh(buildBvh(boxes), 9), Error);
  Bvh oneLeaf;  // a leaf of three boxes does not fit a node of two
  oneLeaf.boxes = {boxes[0], boxes[1], boxes[2]};
  oneLeaf.nodes = {BvhNode{glm::vec3(0.0f), 0, glm::vec3(3.0f), 3}};
  ASSERT_EQ(validateBvh(oneLeaf), "");
  EXPECT_THROW(collapseBvh(oneLeaf, 2), Error);
  EXPECT_EQ(validateWideBvh(collapseBvh(oneLeaf, 3)), "");
}

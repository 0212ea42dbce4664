#pragma once
// A bounding-volume hierarchy over disjoint boxes (thesis §6.5): binned-SAH build on the CPU,
// flattened into 2-wide nodes for an SSBO. Boxes are in cell (leaf-index) space.
#include <cstdint>
#include <string>
#include <vector>

#include "voxflow/bvh/clustering.hpp"

namespace voxflow::bvh {

// 32 bytes, laid out as two vec4 for std430: (lo, leftOrFirst) and (hi, count).
struct BvhNode {
  glm::vec3 lo{0.0f};
  std::int32_t leftOrFirst =
      0;  // inner node: left child (the right one follows it); leaf: first box
  glm::vec3 hi{0.0f};
  std::int32_t count =
      0;  // 0: inner node; else the leaf's boxes [leftOrFirst, leftOrFirst + count)
};
static_assert(sizeof(BvhNode) == 32);

struct Bvh {
  std::vector<BvhNode> nodes;  // nodes[0] is the root (when there are boxes)
  std::vector<CellBox> boxes;  // reordered so each leaf's boxes are contiguous
  int depth = 0;
  double buildMs = 0.0;
};

struct BvhBuildOptions {
  int maxLeafBoxes = 2;  // a leaf holds at most this many boxes
  int bins = 16;         // SAH candidates per axis (2 to 32)
  bool allAxes = true;   // bin all three axes (false: only each node's widest, for comparison)
};

// Builds over `boxes` (any count, 0 included). Throws voxflow::Error for bad options.
Bvh buildBvh(const std::vector<CellBox>& boxes, const BvhBuildOptions& options = {});

// Empty when `bvh` is valid: every box in exactly one leaf, reachable once from the root, every
// node's bounds containing its children's (or its boxes'); else what is wrong.
std::string validateBvh(const Bvh& bvh);

// One child of a wide node, 32 bytes as two vec4 for std430: its bounds, what it is (`code` >= 0:
// the wide node of that index; < 0: the box ~code, whose bounds these are) and, repeated in
// every child of a node, how many children the node has.
struct WideChild {
  glm::vec3 lo{0.0f};
  std::int32_t code = 0;
  glm::vec3 hi{0.0f};
  std::int32_t siblings = 0;
};
static_assert(sizeof(WideChild) == 32);

// A BVH whose nodes hold up to `width` children with the children's bounds in the parent
// (docs/design-decisions.md, "The BVH's traversal"): a ray tests all of a node's children with
// one node read, and boxes are children themselves, so no leaf level is read apart.
struct WideBvh {
  int width = 4;
  std::vector<WideChild> children;  // node i's children: [i * width, i * width + siblings)
  std::vector<CellBox> boxes;       // the binary tree's order; a box child's code is ~index
  int depth = 0;                    // wide levels from the root to the deepest box
  std::size_t nodeCount() const { return children.size() / static_cast<std::size_t>(width); }
};

// Collapses `binary` into nodes of 2 to 8 children: each wide node takes its binary node's
// children and keeps opening the one of largest surface area (an inner node into its two
// children, a leaf into its boxes) while they fit. Throws voxflow::Error for a bad width or a
// binary leaf of more boxes than `width`.
WideBvh collapseBvh(const Bvh& binary, int width);

// Empty when `wide` is valid: every box a child exactly once, every node reached once from the
// root, each child's bounds those of its box or containing its node's children; else what is
// wrong.
std::string validateWideBvh(const WideBvh& wide);

}  // namespace voxflow::bvh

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
};

// Builds over `boxes` (any count, 0 included). Throws voxflow::Error for bad options.
Bvh buildBvh(const std::vector<CellBox>& boxes, const BvhBuildOptions& options = {});

// Empty when `bvh` is valid: every box in exactly one leaf, reachable once from the root, every
// node's bounds containing its children's (or its boxes'); else what is wrong.
std::string validateBvh(const Bvh& bvh);

}  // namespace voxflow::bvh

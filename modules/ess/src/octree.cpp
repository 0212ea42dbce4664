#include "voxflow/ess/octree.hpp"

#include <algorithm>
#include <string>

#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::ess {

OctreeLayout octreeLayout(glm::ivec3 gridDims) {
  if (glm::any(glm::lessThan(gridDims, glm::ivec3(1)))) {
    throw Error("octree over an empty brick grid (" + std::to_string(gridDims.x) + "x" +
                std::to_string(gridDims.y) + "x" + std::to_string(gridDims.z) + ")");
  }
  OctreeLayout layout;
  glm::ivec3 d = gridDims;
  for (;;) {
    layout.levelDims.push_back(d);
    layout.levelOffset.push_back(layout.nodeCount);
    layout.nodeCount += static_cast<std::size_t>(d.x) * d.y * d.z;
    if (d == glm::ivec3(1)) break;
    d = (d + 1) / 2;
  }
  return layout;
}

std::vector<OctreeNode> octreeNodeFlags(const OctreeLayout& layout,
                                        const std::vector<std::uint8_t>& brickActive,
                                        const std::vector<std::uint32_t>& brickVoxels,
                                        double marchShare) {
  const glm::ivec3 g = layout.levelDims.front();
  const std::size_t bricks = static_cast<std::size_t>(g.x) * g.y * g.z;
  if (brickActive.size() != bricks || brickVoxels.size() != bricks) {
    throw Error("octree: " + std::to_string(brickActive.size()) + " brick flags and " +
                std::to_string(brickVoxels.size()) + " voxel counts for a grid of " +
                std::to_string(bricks) + " bricks");
  }
  // Per node while building (each level reads the one below): its voxels, those in active
  // bricks, and whether a brick below it is active.
  std::vector<std::uint64_t> voxels(layout.nodeCount), activeVoxels(layout.nodeCount);
  std::vector<OctreeNode> flags(layout.nodeCount, OctreeNode::Skip);
  for (std::size_t i = 0; i < bricks; ++i) {
    voxels[i] = brickVoxels[i];
    activeVoxels[i] = brickActive[i] ? brickVoxels[i] : 0;
    flags[i] = brickActive[i] ? OctreeNode::March : OctreeNode::Skip;
  }
  for (int l = 1; l < layout.levels(); ++l) {
    const glm::ivec3 d = layout.levelDims[static_cast<std::size_t>(l)];
    const glm::ivec3 below = layout.levelDims[static_cast<std::size_t>(l - 1)];
    tbb::parallel_for(0, d.z, [&](int z) {
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          std::uint64_t all = 0, active = 0;
          bool any = false;
          for (int cz = 2 * z; cz < std::min(2 * z + 2, below.z); ++cz)
            for (int cy = 2 * y; cy < std::min(2 * y + 2, below.y); ++cy)
              for (int cx = 2 * x; cx < std::min(2 * x + 2, below.x); ++cx) {
                const std::size_t c = layout.index(l - 1, {cx, cy, cz});
                all += voxels[c];
                active += activeVoxels[c];
                any = any || flags[c] != OctreeNode::Skip;
              }
          const std::size_t n = layout.index(l, {x, y, z});
          voxels[n] = all;
          activeVoxels[n] = active;
          const bool dense = static_cast<double>(active) > marchShare * static_cast<double>(all);
          flags[n] = !any ? OctreeNode::Skip : dense ? OctreeNode::March : OctreeNode::Descend;
        }
      }
    });
  }
  return flags;
}

std::vector<std::uint8_t> octreeLeafCodes(const OctreeLayout& layout,
                                          const std::vector<OctreeNode>& flags) {
  if (flags.size() != layout.nodeCount) {
    throw Error("octree: " + std::to_string(flags.size()) + " node flags for a layout of " +
                std::to_string(layout.nodeCount) + " nodes");
  }
  if (layout.levels() > 0x7f) {
    throw Error("octree: " + std::to_string(layout.levels()) + " levels do not fit a leaf code");
  }
  const glm::ivec3 g = layout.levelDims.front();
  std::vector<std::uint8_t> codes(static_cast<std::size_t>(g.x) * g.y * g.z);
  const int top = layout.levels() - 1;
  tbb::parallel_for(0, g.z, [&](int z) {
    for (int y = 0; y < g.y; ++y) {
      for (int x = 0; x < g.x; ++x) {
        const glm::ivec3 leaf(x, y, z);
        int level = top;
        OctreeNode flag = flags[layout.index(level, leaf >> level)];
        while (flag == OctreeNode::Descend && level > 0) {
          --level;
          flag = flags[layout.index(level, leaf >> level)];
        }
        // A leaf is never descended into: an active one is marched.
        const bool marched = flag != OctreeNode::Skip;
        codes[layout.index(0, leaf)] =
            static_cast<std::uint8_t>(level | (marched ? kLeafMarched : 0));
      }
    }
  });
  return codes;
}

std::vector<std::uint32_t> brickVoxelCounts(const BrickStatistics& stats) {
  std::vector<std::uint32_t> voxels(stats.brickCount());
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const glm::ivec3 b = stats.coord(i);
    const glm::ivec3 n = stats.lastVoxel(b) - stats.firstVoxel(b) + 1;
    voxels[i] = static_cast<std::uint32_t>(n.x) * static_cast<std::uint32_t>(n.y) *
                static_cast<std::uint32_t>(n.z);
  }
  return voxels;
}

std::vector<std::uint8_t> octreeMarchedLeaves(const BrickStatistics& stats,
                                              const std::vector<std::uint8_t>& brickActive,
                                              double marchShare) {
  const OctreeLayout layout = octreeLayout(stats.gridDims);
  const std::vector<std::uint8_t> codes = octreeLeafCodes(
      layout, octreeNodeFlags(layout, brickActive, brickVoxelCounts(stats), marchShare));
  std::vector<std::uint8_t> marched(codes.size());
  for (std::size_t i = 0; i < codes.size(); ++i) marched[i] = (codes[i] & kLeafMarched) != 0;
  return marched;
}

}  // namespace voxflow::ess

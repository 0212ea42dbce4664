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

std::vector<std::uint32_t> octreeActiveBits(const OctreeLayout& layout,
                                            const std::vector<std::uint8_t>& brickActive) {
  const glm::ivec3 g = layout.levelDims.front();
  if (brickActive.size() != static_cast<std::size_t>(g.x) * g.y * g.z) {
    throw Error("octree: " + std::to_string(brickActive.size()) + " brick flags for a grid of " +
                std::to_string(static_cast<std::size_t>(g.x) * g.y * g.z) + " bricks");
  }
  // Flags as bytes while building (each level reads the one below), packed to bits at the end.
  std::vector<std::uint8_t> flags(layout.nodeCount);
  std::copy(brickActive.begin(), brickActive.end(), flags.begin());
  for (int l = 1; l < layout.levels(); ++l) {
    const glm::ivec3 d = layout.levelDims[static_cast<std::size_t>(l)];
    const glm::ivec3 below = layout.levelDims[static_cast<std::size_t>(l - 1)];
    tbb::parallel_for(0, d.z, [&](int z) {
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          std::uint8_t any = 0;
          for (int cz = 2 * z; cz < std::min(2 * z + 2, below.z); ++cz)
            for (int cy = 2 * y; cy < std::min(2 * y + 2, below.y); ++cy)
              for (int cx = 2 * x; cx < std::min(2 * x + 2, below.x); ++cx)
                any |= flags[layout.index(l - 1, {cx, cy, cz})];
          flags[layout.index(l, {x, y, z})] = any != 0;
        }
      }
    });
  }
  std::vector<std::uint32_t> bits((layout.nodeCount + 31) / 32, 0u);
  tbb::parallel_for(std::size_t{0}, bits.size(), [&](std::size_t w) {
    std::uint32_t word = 0;
    const std::size_t end = std::min(layout.nodeCount, (w + 1) * 32);
    for (std::size_t i = w * 32; i < end; ++i) word |= std::uint32_t{flags[i]} << (i - w * 32);
    bits[w] = word;
  });
  return bits;
}

}  // namespace voxflow::ess

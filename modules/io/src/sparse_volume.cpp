#include "voxflow/io/sparse_volume.hpp"

#include <tbb/parallel_for.h>

#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"

namespace voxflow::io::detail {

namespace {
int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}
}  // namespace

std::shared_ptr<Volume> densify(const SparseGrid& grid) {
  constexpr int kLeaf = 8;
  glm::ivec3 lo, hi;
  for (int c = 0; c < 3; ++c) {
    lo[c] = floorDiv(grid.indexMin[c], kLeaf) * kLeaf;
    hi[c] = floorDiv(grid.indexMax[c], kLeaf) * kLeaf + kLeaf - 1;
  }
  const glm::ivec3 dims = hi - lo + 1;
  const std::size_t count =
      checkedVoxelCount(glm::i64vec3(dims), VoxelFormat::F32, "the grid's active box");
  std::vector<std::byte> bytes(count * sizeof(float));
  auto* out = reinterpret_cast<float*>(bytes.data());
  tbb::parallel_for(tbb::blocked_range<int>(0, dims.z), [&](const tbb::blocked_range<int>& r) {
    const auto lookup = grid.makeLookup();
    for (int z = r.begin(); z != r.end(); ++z) {
      for (int y = 0; y < dims.y; ++y) {
        float* row = out + (static_cast<std::size_t>(z) * dims.y + y) * dims.x;
        for (int x = 0; x < dims.x; ++x) row[x] = lookup(lo + glm::ivec3(x, y, z));
      }
    }
  });
  auto volume = std::make_shared<Volume>(dims, VoxelFormat::F32, std::move(bytes));
  glm::dvec3 spacing;
  glm::dmat4 model(1.0);
  for (int c = 0; c < 3; ++c) {
    spacing[c] = glm::length(grid.axis[c]);
    if (!(spacing[c] > 0.0)) throw Error("the grid's index-to-world map is singular");
    model[c] = glm::dvec4(grid.axis[c] / spacing[c], 0.0);
  }
  volume->setSpacing(spacing);
  glm::dvec3 corner = grid.worldOfIndexZero;
  for (int c = 0; c < 3; ++c) corner += grid.axis[c] * (lo[c] - 0.5);
  model[3] = glm::dvec4(corner, 1.0);
  volume->setModelMatrix(model);
  volume->computeRanges();

  // Block ranges: tiles (constant over each leaf-sized block) unless a leaf stores the block.
  auto blocks = std::make_shared<BlockRanges>();
  blocks->blockSize = kLeaf;
  blocks->gridDims = dims / kLeaf;
  blocks->source = grid.source;
  const std::size_t n =
      static_cast<std::size_t>(blocks->gridDims.x) * blocks->gridDims.y * blocks->gridDims.z;
  blocks->minValue.resize(n);
  blocks->maxValue.resize(n);
  const glm::ivec3 g = blocks->gridDims;
  tbb::parallel_for(tbb::blocked_range<int>(0, g.z), [&](const tbb::blocked_range<int>& r) {
    const auto lookup = grid.makeLookup();
    for (int z = r.begin(); z != r.end(); ++z) {
      for (int y = 0; y < g.y; ++y) {
        for (int x = 0; x < g.x; ++x) {
          const std::size_t i = (static_cast<std::size_t>(z) * g.y + y) * g.x + x;
          const float v = lookup(lo + glm::ivec3(x, y, z) * kLeaf);
          blocks->minValue[i] = blocks->maxValue[i] = v;
        }
      }
    }
  });
  for (const SparseLeaf& leaf : grid.leaves) {
    const glm::ivec3 b = (leaf.origin - lo) / kLeaf;
    if (glm::any(glm::lessThan(leaf.origin, lo)) || glm::any(glm::greaterThanEqual(b, g))) continue;
    const std::size_t i = (static_cast<std::size_t>(b.z) * g.y + b.y) * g.x + b.x;
    blocks->minValue[i] = leaf.minValue;
    blocks->maxValue[i] = leaf.maxValue;
    ++blocks->storedBlocks;
  }
  volume->representations().set(std::shared_ptr<BlockRanges>(std::move(blocks)));
  return volume;
}

}  // namespace voxflow::io::detail

#include "voxflow/io/sparse_volume.hpp"

#include <sys/mman.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow::io::detail {

namespace {
int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}
}  // namespace

SparseLeaf leafSummary(glm::ivec3 origin, const std::function<float(std::uint32_t)>& value) {
  SparseLeaf leaf{origin, std::numeric_limits<float>::infinity(),
                  -std::numeric_limits<float>::infinity(), 0};
  for (std::uint32_t v = 0; v < 512; ++v) {
    const float x = value(v);
    if (!std::isfinite(x)) {
      ++leaf.nonFinite;
      continue;
    }
    leaf.minValue = std::min(leaf.minValue, x);
    leaf.maxValue = std::max(leaf.maxValue, x);
  }
  return leaf;
}

namespace {
constexpr int kLeaf = 8;

// The leaf-aligned box of the active voxels: its first index and its dimensions.
std::pair<glm::ivec3, glm::ivec3> leafAlignedBox(const SparseGrid& grid) {
  glm::ivec3 lo, hi;
  for (int c = 0; c < 3; ++c) {
    lo[c] = floorDiv(grid.indexMin[c], kLeaf) * kLeaf;
    hi[c] = floorDiv(grid.indexMax[c], kLeaf) * kLeaf + kLeaf - 1;
  }
  return {lo, hi - lo + 1};
}

// The grid's index-to-world map as the volume's spacing and model matrix (voxel centres at
// integer indices, the box starting at `lo`).
void placeInWorld(Volume& volume, const SparseGrid& grid, glm::ivec3 lo) {
  glm::dvec3 spacing;
  glm::dmat4 model(1.0);
  for (int c = 0; c < 3; ++c) {
    spacing[c] = glm::length(grid.axis[c]);
    if (!(spacing[c] > 0.0)) throw Error("the grid's index-to-world map is singular");
    model[c] = glm::dvec4(grid.axis[c] / spacing[c], 0.0);
  }
  volume.setSpacing(spacing);
  glm::dvec3 corner = grid.worldOfIndexZero;
  for (int c = 0; c < 3; ++c) corner += grid.axis[c] * (lo[c] - 0.5);
  model[3] = glm::dvec4(corner, 1.0);
  volume.setModelMatrix(model);
}

// Boxes of the active box, block by block from a SparseBlocks (infinity read as NaN, as the
// plain layouts read it: what VolumeSource renders).
class SparseRegions final : public VoxelRegionReader {
 public:
  SparseRegions(std::shared_ptr<const SparseBlocks> blocks, glm::ivec3 lo)
      : blocks_(std::move(blocks)), lo_(lo) {}
  void read(glm::ivec3 lo, glm::ivec3 hi, std::byte* dst, std::size_t rowStride,
            std::size_t sliceStride) const override {
    const glm::ivec3 first = lo / kLeaf, last = (hi - 1) / kLeaf;
    const glm::ivec3 n = last - first + 1;
    const std::size_t count = static_cast<std::size_t>(n.x) * n.y * n.z;
    auto* out = reinterpret_cast<float*>(dst);
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
      const glm::ivec3 b =
          first + glm::ivec3(static_cast<int>(i % n.x), static_cast<int>(i / n.x % n.y),
                             static_cast<int>(i / n.x / n.y));
      const glm::ivec3 b0 = b * kLeaf;
      float values[kLeaf * kLeaf * kLeaf];
      blocks_->block(lo_ + b0, values);
      const glm::ivec3 from = glm::max(b0, lo), to = glm::min(b0 + kLeaf, hi);
      for (int z = from.z; z < to.z; ++z) {
        for (int y = from.y; y < to.y; ++y) {
          float* row = out + static_cast<std::size_t>(z - lo.z) * sliceStride +
                       static_cast<std::size_t>(y - lo.y) * rowStride;
          const float* in = values + ((z - b0.z) * kLeaf + (y - b0.y)) * kLeaf;
          for (int x = from.x; x < to.x; ++x) {
            float v = in[x - b0.x];
            if (std::isinf(v)) v = std::numeric_limits<float>::quiet_NaN();
            std::uint32_t bits;
            std::memcpy(&bits, &v, 4);
            if (bits != 0)
              row[x - lo.x] = v;  // zeros stay untouched pages (VoxelRegionReader::read)
          }
        }
      }
    });
  }
  std::string describe() const override { return blocks_->describe(); }
  std::optional<std::uint64_t> fileBytesRead() const override { return blocks_->bytesRead(); }

 private:
  std::shared_ptr<const SparseBlocks> blocks_;
  glm::ivec3 lo_;
};
}  // namespace

std::shared_ptr<Volume> sparseOnDemand(const SparseGrid& grid,
                                       std::shared_ptr<const SparseBlocks> blocks) {
  const auto box = leafAlignedBox(grid);
  const glm::ivec3 lo = box.first, dims = box.second;
  checkedVoxelCount(glm::i64vec3(dims), VoxelFormat::F32, "the grid's active box");
  auto volume = Volume::readOnDemand(dims, VoxelFormat::F32,
                                     std::make_shared<SparseRegions>(std::move(blocks), lo));
  placeInWorld(*volume, grid, lo);
  return volume;
}

std::shared_ptr<Volume> densify(const SparseGrid& grid) {
  const auto box = leafAlignedBox(grid);
  const glm::ivec3 lo = box.first, dims = box.second;
  const std::size_t count =
      checkedVoxelCount(glm::i64vec3(dims), VoxelFormat::F32, "the grid's active box");
  const std::size_t bytes = count * sizeof(float);
  requireMemory(bytes, "the grid's active box (" + std::to_string(dims.x) + " x " +
                           std::to_string(dims.y) + " x " + std::to_string(dims.z) +
                           " f32 voxels)");

  // Blocks: a tile's value (constant over each leaf-sized block) unless a leaf stores the block.
  auto blocks = std::make_shared<BlockRanges>();
  blocks->blockSize = kLeaf;
  blocks->gridDims = dims / kLeaf;
  blocks->source = grid.source;
  const glm::ivec3 g = blocks->gridDims;
  const std::size_t n = static_cast<std::size_t>(g.x) * g.y * g.z;
  blocks->minValue.resize(n);
  blocks->maxValue.resize(n);
  std::vector<std::uint8_t> stored(n, 0);
  std::size_t nonFinite = 0;
  for (const SparseLeaf& leaf : grid.leaves) {
    const glm::ivec3 b = (leaf.origin - lo) / kLeaf;
    if (glm::any(glm::lessThan(leaf.origin, lo)) || glm::any(glm::greaterThanEqual(b, g))) continue;
    const std::size_t i = (static_cast<std::size_t>(b.z) * g.y + b.y) * g.x + b.x;
    blocks->minValue[i] = leaf.minValue;
    blocks->maxValue[i] = leaf.maxValue;
    stored[i] = 1;
    nonFinite += leaf.nonFinite;
    ++blocks->storedBlocks;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, g.z), [&](const tbb::blocked_range<int>& r) {
    const auto lookup = grid.makeLookup();
    for (int z = r.begin(); z != r.end(); ++z) {
      for (int y = 0; y < g.y; ++y) {
        for (int x = 0; x < g.x; ++x) {
          const std::size_t i = (static_cast<std::size_t>(z) * g.y + y) * g.x + x;
          if (stored[i]) continue;
          const float v = lookup(lo + glm::ivec3(x, y, z) * kLeaf);
          blocks->minValue[i] = blocks->maxValue[i] = v;
        }
      }
    }
  });

  // The voxels, in memory committed only where written.
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                      MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (memory == MAP_FAILED) {
    throw Error("cannot reserve " + std::to_string(bytes >> 20) + " MiB of address space for the " +
                std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                std::to_string(dims.z) + " active box");
  }
  std::shared_ptr<void> keeper(memory, [bytes](void* p) { munmap(p, bytes); });
  auto* out = static_cast<float*>(memory);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.z), [&](const tbb::blocked_range<int>& r) {
    const auto lookup = grid.makeLookup();
    for (int bz = r.begin(); bz != r.end(); ++bz) {
      for (int by = 0; by < g.y; ++by) {
        for (int bx = 0; bx < g.x; ++bx) {
          const std::size_t i = (static_cast<std::size_t>(bz) * g.y + by) * g.x + bx;
          const float tile = blocks->minValue[i];
          if (!stored[i] && tile == 0.0f) continue;  // zero pages stay uncommitted
          const glm::ivec3 b0 = glm::ivec3(bx, by, bz) * kLeaf;
          for (int z = 0; z < kLeaf; ++z) {
            for (int y = 0; y < kLeaf; ++y) {
              float* row =
                  out + (static_cast<std::size_t>(b0.z + z) * dims.y + b0.y + y) * dims.x + b0.x;
              for (int x = 0; x < kLeaf; ++x) {
                row[x] = stored[i] ? lookup(lo + b0 + glm::ivec3(x, y, z)) : tile;
              }
            }
          }
        }
      }
    }
  });
  auto volume = std::make_shared<Volume>(dims, VoxelFormat::F32,
                                         static_cast<const std::byte*>(memory), std::move(keeper));
  placeInWorld(*volume, grid, lo);
  ValueRange range{std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()};
  for (std::size_t i = 0; i < n; ++i) {
    if (!(blocks->minValue[i] <= blocks->maxValue[i])) continue;  // a leaf of non-finite values
    range.min = std::min(range.min, double(blocks->minValue[i]));
    range.max = std::max(range.max, double(blocks->maxValue[i]));
  }
  if (!(range.min <= range.max)) range = {0.0, 0.0};
  volume->setRanges(range, nonFinite);
  volume->representations().set(std::shared_ptr<BlockRanges>(std::move(blocks)));
  return volume;
}

}  // namespace voxflow::io::detail

#pragma once
// A brick pool with a page table (thesis §6.5.1, §6.5.3): only the active bricks of a volume
// live on the GPU, each with a one-voxel apron on every side so a trilinear sample inside a
// brick never reads a neighbour's slot. The page table (one texel per brick) holds each
// brick's slot, or -1 when the brick is not resident. glsl/lib/brick_pool.glsl samples through
// it and returns exactly what the dense texture would, or NaN (transparent) for a sample whose
// brick is not resident. Volumes larger than the GL 3D-texture limit fit as long as their active
// bricks do.
#include <memory>

#include "voxflow/core/volume.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow::gl {

class BrickPool {
 public:
  // Uploads the bricks flagged in `active` (size: stats.brickCount()). Throws a Backend-kind
  // voxflow::Error when the pool would exceed the GL 3D-texture limit.
  BrickPool(const Volume& volume, const ess::BrickStatistics& stats,
            const std::vector<std::uint8_t>& active, const Context& ctx);

  const Texture& pool() const { return *pool_; }
  const Texture& pageTable() const { return *pageTable_; }
  std::size_t residentBricks() const { return resident_; }
  glm::ivec3 slotGrid() const { return slots_; }
  std::size_t poolBytes() const { return pool_->byteSize() + pageTable_->byteSize(); }
  bool hasInvalidVoxels() const { return invalid_; }
  // normalised value = texel * valueMap.x + valueMap.y (as for the dense texture)
  glm::vec2 valueMap() const { return valueMap_; }

  // Binds the pool to texture unit `poolUnit`, the page table to `tableUnit`, and sets the
  // uniforms of lib/brick_pool.glsl on `program`.
  void bind(const Program& program, GLuint poolUnit, GLuint tableUnit) const;

 private:
  std::shared_ptr<Texture> pool_;
  std::shared_ptr<Texture> pageTable_;
  glm::ivec3 volumeDims_;
  int brickSize_;
  glm::ivec3 slots_;
  std::size_t resident_ = 0;
  bool invalid_ = false;
  glm::vec2 valueMap_;
};

}  // namespace voxflow::gl

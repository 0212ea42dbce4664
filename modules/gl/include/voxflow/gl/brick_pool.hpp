#pragma once
// A brick pool with a page table (thesis §6.5.1, §6.5.3): only the active bricks of a volume
// live on the GPU, each with a one-voxel apron on every side so a trilinear sample inside a
// brick never reads a neighbour's slot. The page table (one texel per brick) holds each
// brick's slot, or -1 when the brick is not resident. glsl/lib/brick_pool.glsl samples through
// it and returns exactly what the dense texture would, or NaN (transparent) for a sample whose
// brick is not resident. Volumes larger than the GL 3D-texture limit fit as long as their active
// bricks do.
//
// Streaming (thesis §5.4): update() moves the pool to a new frame or a new resident set by
// uploading only the bricks that changed or became resident; slots of bricks that left are
// reused. Bricks travel through a persistently mapped staging ring guarded by fences, so the
// CPU writes the next bricks while the GPU still copies earlier ones.
#include <memory>
#include <vector>

#include "voxflow/core/volume.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"
#include "voxflow/gl/volume_texture.hpp"

namespace voxflow::gl {

class StagingRing;

class BrickPool {
 public:
  // Uploads the bricks flagged in `resident` (size: stats.brickCount()), with slots for at
  // least `minSlots` bricks (room to grow when streaming). Throws a Backend-kind voxflow::Error
  // when the pool would exceed the GL 3D-texture limit.
  // With `gradients`, a second pool of the same slots holds each slot voxel's gradient texel
  // (writeGradientTexel: what the dense gradient texture holds there), so shading through the
  // pool takes one fetch per gradient too; the volume must have finite voxels.
  BrickPool(const Volume& volume, const ess::BrickStatistics& stats,
            const std::vector<std::uint8_t>& resident, const Context& ctx, std::size_t minSlots = 0,
            bool gradients = false);
  ~BrickPool();
  BrickPool(const BrickPool&) = delete;
  BrickPool& operator=(const BrickPool&) = delete;

  // Moves the pool to `volume` with `resident` bricks, where `changed` lists the bricks whose
  // voxels (apron included) differ from the volume the pool holds now. Uploads the changed
  // resident bricks and the newly resident ones (with gradients, the changed bricks' neighbours
  // too: their gradient slots read a voxel further), frees the slots of bricks no longer
  // resident. Returns false, leaving the pool as it was, when the new state cannot be streamed
  // (another brick grid, texel layout or value map, or more resident bricks than slots): build a
  // new pool then.
  bool update(const Volume& volume, const ess::BrickStatistics& stats,
              const std::vector<std::uint8_t>& resident, const std::vector<std::uint32_t>& changed);

  const Texture& pool() const { return *pool_; }
  const Texture& pageTable() const { return *pageTable_; }
  bool hasGradients() const { return gradientPool_ != nullptr; }
  const Texture& gradientPool() const { return *gradientPool_; }
  std::size_t residentBricks() const { return resident_; }
  std::size_t slotCount() const { return static_cast<std::size_t>(slots_.x) * slots_.y * slots_.z; }
  glm::ivec3 slotGrid() const { return slots_; }
  std::size_t poolBytes() const {
    return pool_->byteSize() + pageTable_->byteSize() +
           (gradientPool_ ? gradientPool_->byteSize() : 0);
  }
  bool hasInvalidVoxels() const { return layout_.invalidVoxels; }
  // normalised value = texel * valueMap.x + valueMap.y (as for the dense texture)
  glm::vec2 valueMap() const { return valueMap_; }
  // Bricks and bytes the constructor or the last update() sent to the GPU.
  std::size_t uploadedBricks() const { return uploadedBricks_; }
  std::size_t uploadedBytes() const {
    return uploadedBricks_ * (slotBytes() + (gradientPool_ ? gradientSlotBytes() : 0));
  }

  // Binds the pool to texture unit `poolUnit`, the page table to `tableUnit`, and sets the
  // uniforms of lib/brick_pool.glsl on `program`; binds the gradient pool (if any) to
  // `gradientUnit`.
  void bind(const Program& program, GLuint poolUnit, GLuint tableUnit, GLuint gradientUnit) const;

 private:
  std::size_t slotBytes() const;
  std::size_t gradientSlotBytes() const;
  glm::ivec3 slotCoord(std::int32_t slot) const;
  void uploadBrick(const Volume& volume, std::size_t brick, std::int32_t slot);
  void uploadPageTable();

  std::shared_ptr<Texture> pool_;
  std::shared_ptr<Texture> pageTable_;
  std::shared_ptr<Texture> gradientPool_;  // RGBA16F, the same slots; null without gradients
  std::unique_ptr<StagingRing> staging_;
  glm::ivec3 volumeDims_;
  glm::ivec3 gridDims_;
  int brickSize_;
  glm::ivec3 slots_;
  TexelLayout layout_{};
  std::size_t resident_ = 0;
  std::size_t uploadedBricks_ = 0;
  glm::vec2 valueMap_;
  ValueRange valueRange_;                // f32 texels are normalised to it on upload
  std::vector<std::int32_t> slotOf_;     // per brick: its slot, or -1
  std::vector<std::int32_t> freeSlots_;  // unused slots, taken from the back
};

}  // namespace voxflow::gl

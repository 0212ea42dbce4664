#include "voxflow/gl/brick_pool.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "voxflow/core/error.hpp"

namespace voxflow::gl {

// A persistently mapped, coherent upload buffer cut into segments, each guarded by a fence: the
// CPU fills one segment while the GPU copies out of the others, and waits only when it comes
// round to a segment whose copies have not finished.
class StagingRing {
 public:
  StagingRing(std::size_t segmentBytes, int segments)
      : segmentBytes_(segmentBytes), fences_(static_cast<std::size_t>(segments), nullptr) {
    const std::size_t bytes = segmentBytes * static_cast<std::size_t>(segments);
    constexpr GLbitfield flags = GL_MAP_WRITE_BIT | GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT;
    buffer_ = std::make_unique<Buffer>(bytes, nullptr, flags);
    mapped_ = static_cast<std::byte*>(
        glMapNamedBufferRange(buffer_->id(), 0, static_cast<GLsizeiptr>(bytes), flags));
    if (!mapped_)
      throw Error("brick pool: mapping the staging buffer failed", {}, ErrorKind::Backend);
  }
  ~StagingRing() {
    for (GLsync f : fences_)
      if (f) glDeleteSync(f);
    glUnmapNamedBuffer(buffer_->id());
  }
  StagingRing(const StagingRing&) = delete;
  StagingRing& operator=(const StagingRing&) = delete;

  // Space for `bytes` (at most one segment): returns its offset in the buffer.
  std::size_t allocate(std::size_t bytes) {
    if (used_ + bytes > segmentBytes_) {
      // Close this segment behind the copies issued from it, move on, and wait for the next
      // segment's earlier copies.
      fences_[current_] = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
      current_ = (current_ + 1) % fences_.size();
      if (GLsync f = fences_[current_]) {
        while (glClientWaitSync(f, GL_SYNC_FLUSH_COMMANDS_BIT, 1'000'000'000) ==
               GL_TIMEOUT_EXPIRED) {
        }
        glDeleteSync(f);
        fences_[current_] = nullptr;
      }
      used_ = 0;
    }
    const std::size_t offset = current_ * segmentBytes_ + used_;
    used_ += bytes;
    return offset;
  }
  std::byte* at(std::size_t offset) const { return mapped_ + offset; }
  GLuint id() const { return buffer_->id(); }

 private:
  std::unique_ptr<Buffer> buffer_;
  std::byte* mapped_ = nullptr;
  std::size_t segmentBytes_;
  std::vector<GLsync> fences_;
  std::size_t current_ = 0;
  std::size_t used_ = 0;
};

namespace {
constexpr std::size_t kStagingSegmentBytes = std::size_t{4} << 20;
constexpr int kStagingSegments = 3;
}  // namespace

BrickPool::BrickPool(const Volume& volume, const ess::BrickStatistics& stats,
                     const std::vector<std::uint8_t>& resident, const Context& ctx,
                     std::size_t minSlots, bool gradients)
    : volumeDims_(volume.dimensions()), gridDims_(stats.gridDims), brickSize_(stats.brickSize) {
  if (stats.volumeDims != volume.dimensions() || resident.size() != stats.brickCount()) {
    throw Error("brick pool: the brick statistics do not belong to this volume");
  }
  std::size_t count = 0;
  for (std::uint8_t a : resident) count += a != 0;
  const int slotSide = brickSize_ + 2;  // brick plus a one-voxel apron on each side
  const int limit = ctx.max3DTextureSize();
  const int perAxis = std::max(1, limit / slotSide);
  // Slots fill x first, then y, then z; keep the pool as small as the resident count allows.
  const std::size_t needed = std::max<std::size_t>({count, minSlots, 1});
  slots_.x = static_cast<int>(std::min<std::size_t>(needed, static_cast<std::size_t>(perAxis)));
  slots_.y = static_cast<int>(
      std::min<std::size_t>((needed + slots_.x - 1) / slots_.x, static_cast<std::size_t>(perAxis)));
  slots_.z = static_cast<int>((needed + static_cast<std::size_t>(slots_.x) * slots_.y - 1) /
                              (static_cast<std::size_t>(slots_.x) * slots_.y));
  if (slots_.z > perAxis) {
    throw Error("brick pool: " + std::to_string(count) + " active bricks of " +
                    std::to_string(brickSize_) + "^3 do not fit into 3D textures of " +
                    std::to_string(limit) + " per side",
                {}, ErrorKind::Backend);
  }
  layout_ = texelLayout(volume, filtersExactly(ctx));
  valueMap_ = glm::vec2(normalisedValueMap(volume));
  valueRange_ = volume.valueRange();
  pool_ = std::make_shared<Texture>(GL_TEXTURE_3D, layout_.internalFormat, slots_ * slotSide,
                                    GL_LINEAR);
  pageTable_ = std::make_shared<Texture>(GL_TEXTURE_3D, GL_RGBA16I, stats.gridDims, GL_NEAREST);
  if (gradients) {
    if (volume.nonFiniteCount() > 0) {
      throw Error("brick pool: precomputed gradients need finite voxels: this volume has " +
                  std::to_string(volume.nonFiniteCount()) + " NaN or infinite ones");
    }
    gradientPool_ =
        std::make_shared<Texture>(GL_TEXTURE_3D, GL_RGBA16F, slots_ * slotSide, GL_LINEAR);
  }
  staging_ = std::make_unique<StagingRing>(
      std::max({kStagingSegmentBytes, slotBytes(), gradientSlotBytes()}), kStagingSegments);

  slotOf_.assign(stats.brickCount(), -1);
  for (std::int32_t s = static_cast<std::int32_t>(slotCount()); s-- > 0;) freeSlots_.push_back(s);
  for (std::size_t i = 0; i < stats.brickCount(); ++i) {
    if (!resident[i]) continue;
    slotOf_[i] = freeSlots_.back();
    freeSlots_.pop_back();
    uploadBrick(volume, i, slotOf_[i]);
  }
  resident_ = count;
  uploadedBricks_ = count;
  checkError("uploading the brick pool");
  uploadPageTable();
}

BrickPool::~BrickPool() = default;

bool BrickPool::update(const Volume& volume, const ess::BrickStatistics& stats,
                       const std::vector<std::uint8_t>& resident,
                       const std::vector<std::uint32_t>& changed) {
  if (stats.volumeDims != volume.dimensions() || resident.size() != stats.brickCount()) {
    throw Error("brick pool: the brick statistics do not belong to this volume");
  }
  const TexelLayout layout = texelLayout(volume, layout_.widened);
  if (volume.dimensions() != volumeDims_ || stats.gridDims != gridDims_ ||
      stats.brickSize != brickSize_ || layout.internalFormat != layout_.internalFormat ||
      layout.invalidVoxels != layout_.invalidVoxels || layout.normalised != layout_.normalised ||
      ((layout.normalised || gradientPool_) && !(volume.valueRange() == valueRange_)) ||
      (gradientPool_ && volume.nonFiniteCount() > 0) ||
      glm::vec2(normalisedValueMap(volume)) != valueMap_) {
    return false;
  }
  std::size_t count = 0;
  for (std::uint8_t a : resident) count += a != 0;
  if (count > slotCount()) return false;

  // Free the slots of bricks that left, then upload changed resident and newly resident ones.
  for (std::size_t i = 0; i < slotOf_.size(); ++i) {
    if (!resident[i] && slotOf_[i] >= 0) {
      freeSlots_.push_back(slotOf_[i]);
      slotOf_[i] = -1;
    }
  }
  std::vector<std::uint8_t> isChanged(slotOf_.size(), 0);
  for (std::uint32_t b : changed) {
    if (b >= isChanged.size()) throw Error("brick pool: a changed brick index is out of range");
    isChanged[b] = 1;
  }
  // A gradient slot reads one voxel beyond its apron: a voxel that changed in a neighbour's
  // brick or apron may change it, so the neighbours of changed bricks go up again too.
  if (gradientPool_) isChanged = ess::dilateBricks(gridDims_, isChanged);
  uploadedBricks_ = 0;
  bool tableChanged = false;
  for (std::size_t i = 0; i < slotOf_.size(); ++i) {
    if (!resident[i]) continue;
    if (slotOf_[i] < 0) {
      slotOf_[i] = freeSlots_.back();
      freeSlots_.pop_back();
      tableChanged = true;
    } else if (!isChanged[i]) {
      continue;
    }
    uploadBrick(volume, i, slotOf_[i]);
    ++uploadedBricks_;
  }
  tableChanged = tableChanged || count != resident_;
  resident_ = count;
  checkError("streaming bricks into the pool");
  if (tableChanged) uploadPageTable();
  return true;
}

std::size_t BrickPool::slotBytes() const {
  const std::size_t side = static_cast<std::size_t>(brickSize_) + 2;
  return side * side * side * layout_.texelBytes;
}

std::size_t BrickPool::gradientSlotBytes() const {
  const std::size_t side = static_cast<std::size_t>(brickSize_) + 2;
  return side * side * side * 4 * sizeof(std::uint16_t);
}

glm::ivec3 BrickPool::slotCoord(std::int32_t slot) const {
  const auto s = static_cast<std::size_t>(slot);
  const auto sx = static_cast<std::size_t>(slots_.x);
  const auto sy = static_cast<std::size_t>(slots_.y);
  return {static_cast<int>(s % sx), static_cast<int>((s / sx) % sy),
          static_cast<int>(s / (sx * sy))};
}

void BrickPool::uploadBrick(const Volume& volume, std::size_t brick, std::int32_t slot) {
  const int slotSide = brickSize_ + 2;
  const std::size_t offset = staging_->allocate(slotBytes());
  // Copy the brick with its apron, clamping at the volume's faces like CLAMP_TO_EDGE.
  const glm::ivec3 b(
      static_cast<int>(brick % static_cast<std::size_t>(gridDims_.x)),
      static_cast<int>((brick / static_cast<std::size_t>(gridDims_.x)) %
                       static_cast<std::size_t>(gridDims_.y)),
      static_cast<int>(brick / (static_cast<std::size_t>(gridDims_.x) * gridDims_.y)));
  const glm::ivec3 origin = b * brickSize_ - 1;
  const glm::ivec3 d = volumeDims_;
  // A volume read on demand reads this brick's box now unless a box holding it was read
  // (a rank's piece, docs/distributed.md); the pool never reads other voxels (the gradients,
  // one voxel more on each side).
  const int reach = gradientPool_ ? 1 : 0;
  volume.makeResident(origin - reach, origin + slotSide + reach);
  const std::byte* voxels = volume.residentData();
  std::byte* dst = staging_->at(offset);
  for (int z = 0; z < slotSide; ++z) {
    const int vz = std::clamp(origin.z + z, 0, d.z - 1);
    for (int y = 0; y < slotSide; ++y) {
      const int vy = std::clamp(origin.y + y, 0, d.y - 1);
      for (int x = 0; x < slotSide; ++x) {
        const int vx = std::clamp(origin.x + x, 0, d.x - 1);
        const std::size_t v = (static_cast<std::size_t>(vz) * d.y + vy) * d.x + vx;
        writeTexel(volume, voxels, layout_, v, dst);
        dst += layout_.texelBytes;
      }
    }
  }
  const glm::ivec3 s = slotCoord(slot) * slotSide;
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, staging_->id());
  glTextureSubImage3D(pool_->id(), 0, s.x, s.y, s.z, slotSide, slotSide, slotSide, layout_.format,
                      layout_.type, reinterpret_cast<const void*>(offset));
  if (gradientPool_) {
    const std::size_t gradientOffset = staging_->allocate(gradientSlotBytes());
    auto* texel = reinterpret_cast<std::uint16_t*>(staging_->at(gradientOffset));
    for (int z = 0; z < slotSide; ++z) {
      for (int y = 0; y < slotSide; ++y) {
        for (int x = 0; x < slotSide; ++x, texel += 4) {
          // Apron voxels outside the volume hold the border voxel's texel (CLAMP_TO_EDGE).
          writeGradientTexel(volume, glm::clamp(origin + glm::ivec3(x, y, z), glm::ivec3(0), d - 1),
                             texel);
        }
      }
    }
    glTextureSubImage3D(gradientPool_->id(), 0, s.x, s.y, s.z, slotSide, slotSide, slotSide,
                        GL_RGBA, GL_HALF_FLOAT, reinterpret_cast<const void*>(gradientOffset));
  }
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
}

void BrickPool::uploadPageTable() {
  // Page table: slot coordinates of each brick, w = 1 when resident.
  std::vector<std::int16_t> table(slotOf_.size() * 4, -1);
  for (std::size_t i = 0; i < slotOf_.size(); ++i) {
    if (slotOf_[i] < 0) continue;
    const glm::ivec3 s = slotCoord(slotOf_[i]);
    for (int k = 0; k < 3; ++k)
      table[i * 4 + static_cast<std::size_t>(k)] = static_cast<std::int16_t>(s[k]);
    table[i * 4 + 3] = 1;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage3D(pageTable_->id(), 0, 0, 0, 0, gridDims_.x, gridDims_.y, gridDims_.z,
                      GL_RGBA_INTEGER, GL_SHORT, table.data());
  checkError("uploading the page table");
}

void BrickPool::bind(const Program& program, GLuint poolUnit, GLuint tableUnit,
                     GLuint gradientUnit) const {
  pool_->bind(poolUnit);
  pageTable_->bind(tableUnit);
  if (gradientPool_) gradientPool_->bind(gradientUnit);
  program.set("brickPool", static_cast<int>(poolUnit));
  program.set("pageTable", static_cast<int>(tableUnit));
  program.set("poolVolumeDims", volumeDims_);
  program.set("poolBrickSize", brickSize_);
  program.set("poolInvSize", glm::vec3(1.0f) / glm::vec3(pool_->size()));
  program.set("poolValueMap", valueMap_);
}

}  // namespace voxflow::gl

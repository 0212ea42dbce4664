#include "voxflow/gl/brick_pool.hpp"

#include <cmath>
#include <cstring>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/gl/volume_texture.hpp"

namespace voxflow::gl {

BrickPool::BrickPool(const Volume& volume, const ess::BrickStatistics& stats,
                     const std::vector<std::uint8_t>& active, const Context& ctx)
    : volumeDims_(volume.dimensions()), brickSize_(stats.brickSize) {
  if (stats.volumeDims != volume.dimensions() || active.size() != stats.brickCount()) {
    throw Error("brick pool: the brick statistics do not belong to this volume");
  }
  for (std::uint8_t a : active) resident_ += a != 0;
  const int slotSide = brickSize_ + 2;  // brick plus a one-voxel apron on each side
  const int limit = ctx.max3DTextureSize();
  const int perAxis = std::max(1, limit / slotSide);
  // Slots fill x first, then y, then z; keep the pool as small as the resident count allows.
  const std::size_t needed = std::max<std::size_t>(resident_, 1);
  slots_.x = static_cast<int>(std::min<std::size_t>(needed, static_cast<std::size_t>(perAxis)));
  slots_.y = static_cast<int>(
      std::min<std::size_t>((needed + slots_.x - 1) / slots_.x, static_cast<std::size_t>(perAxis)));
  slots_.z = static_cast<int>((needed + static_cast<std::size_t>(slots_.x) * slots_.y - 1) /
                              (static_cast<std::size_t>(slots_.x) * slots_.y));
  if (slots_.z > perAxis) {
    throw Error("brick pool: " + std::to_string(resident_) + " active bricks of " +
                    std::to_string(brickSize_) + "^3 do not fit into 3D textures of " +
                    std::to_string(limit) + " per side",
                {}, ErrorKind::Backend);
  }
  const TexelLayout layout = texelLayout(volume);
  invalid_ = layout.invalidVoxels;
  valueMap_ = glm::vec2(normalisedValueMap(volume));
  const std::size_t texelBytes = layout.texelBytes;
  pool_ =
      std::make_shared<Texture>(GL_TEXTURE_3D, layout.internalFormat, slots_ * slotSide, GL_LINEAR);
  pageTable_ = std::make_shared<Texture>(GL_TEXTURE_3D, GL_RGBA16I, stats.gridDims, GL_NEAREST);

  // Page table: slot coordinates of each brick, w = 1 when resident.
  std::vector<std::int16_t> table(stats.brickCount() * 4, -1);
  std::vector<std::byte> staging(static_cast<std::size_t>(slotSide) * slotSide * slotSide *
                                 texelBytes);
  const glm::ivec3 d = volumeDims_;
  std::size_t slot = 0;
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (std::size_t i = 0; i < stats.brickCount(); ++i) {
    if (!active[i]) continue;
    const glm::ivec3 b = stats.coord(i);
    const glm::ivec3 s(static_cast<int>(slot % static_cast<std::size_t>(slots_.x)),
                       static_cast<int>((slot / static_cast<std::size_t>(slots_.x)) %
                                        static_cast<std::size_t>(slots_.y)),
                       static_cast<int>(slot / (static_cast<std::size_t>(slots_.x) * slots_.y)));
    for (int k = 0; k < 3; ++k)
      table[i * 4 + static_cast<std::size_t>(k)] = static_cast<std::int16_t>(s[k]);
    table[i * 4 + 3] = 1;
    // Copy the brick with its apron, clamping at the volume's faces like CLAMP_TO_EDGE.
    const glm::ivec3 origin = b * brickSize_ - 1;
    std::byte* dst = staging.data();
    for (int z = 0; z < slotSide; ++z) {
      const int vz = std::clamp(origin.z + z, 0, d.z - 1);
      for (int y = 0; y < slotSide; ++y) {
        const int vy = std::clamp(origin.y + y, 0, d.y - 1);
        for (int x = 0; x < slotSide; ++x) {
          const int vx = std::clamp(origin.x + x, 0, d.x - 1);
          const std::size_t v = (static_cast<std::size_t>(vz) * d.y + vy) * d.x + vx;
          writeTexel(volume, layout, v, dst);
          dst += texelBytes;
        }
      }
    }
    glTextureSubImage3D(pool_->id(), 0, s.x * slotSide, s.y * slotSide, s.z * slotSide, slotSide,
                        slotSide, slotSide, layout.format, layout.type, staging.data());
    ++slot;
  }
  checkError("uploading the brick pool");
  glTextureSubImage3D(pageTable_->id(), 0, 0, 0, 0, stats.gridDims.x, stats.gridDims.y,
                      stats.gridDims.z, GL_RGBA_INTEGER, GL_SHORT, table.data());
  checkError("uploading the page table");
}

void BrickPool::bind(const Program& program, GLuint poolUnit, GLuint tableUnit) const {
  pool_->bind(poolUnit);
  pageTable_->bind(tableUnit);
  program.set("brickPool", static_cast<int>(poolUnit));
  program.set("pageTable", static_cast<int>(tableUnit));
  glProgramUniform3i(program.id(), program.location("poolVolumeDims"), volumeDims_.x, volumeDims_.y,
                     volumeDims_.z);
  program.set("poolBrickSize", brickSize_);
  program.set("poolInvSize", glm::vec3(1.0f) / glm::vec3(pool_->size()));
  program.set("poolValueMap", valueMap_);
}

}  // namespace voxflow::gl

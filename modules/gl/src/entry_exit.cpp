#include "voxflow/gl/entry_exit.hpp"
#include "voxflow/gl/bindings.hpp"

#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow::gl {

const EntryExitImages* EntryExitCache::find(const Volume& volume, const ViewLayout& layout,
                                            const Context& ctx) const {
  const bool sameContext = context_ == ctx.identity();
  if (!images_.entry || !sameContext || volume.textureToWorld() != textureToWorld_ ||
      !(layout == layout_)) {
    return nullptr;
  }
  return &images_;
}

void EntryExitCache::store(const Volume& volume, const ViewLayout& layout, const Context& ctx,
                           EntryExitImages images) {
  context_ = ctx.identity();
  textureToWorld_ = volume.textureToWorld();
  layout_ = layout;
  images_ = std::move(images);
}

EntryExitImages dispatchEntryExitPoints(const Program& program, const Volume& volume,
                                        glm::ivec2 size, std::shared_ptr<const ViewLayout> layout,
                                        ViewShare share) {
  if (!share.all()) {
    program.set("viewRank", share.rank);
    program.set("viewRanks", share.ranks);
  }
  const glm::dmat4 worldToTexture = glm::inverse(volume.textureToWorld());
  glProgramUniformMatrix4dv(program.id(), program.location("worldToTexture"), 1, GL_FALSE,
                            &worldToTexture[0][0]);
  auto entryTex =
      std::make_shared<Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(size, 1), GL_NEAREST);
  auto exitTex =
      std::make_shared<Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(size, 1), GL_NEAREST);
  entryTex->bindImage(binding::IMG_ENTRY_POINTS, GL_WRITE_ONLY);
  exitTex->bindImage(binding::IMG_EXIT_POINTS, GL_WRITE_ONLY);
  program.dispatchCovering(glm::ivec3(size, 1), glm::ivec3(8, 8, 1));
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  EntryExitImages out{imageFromTexture(entryTex, PixelFormat::RGBA32F),
                      imageFromTexture(exitTex, PixelFormat::RGBA32F)};
  out.entry->setViewLayout(layout);
  out.exit->setViewLayout(std::move(layout));
  return out;
}

}  // namespace voxflow::gl

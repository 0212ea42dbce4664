#include "raycasting/entry_exit_points.hpp"

#include "voxflow/core/evaluator.hpp"
#include "voxflow/gl/camera_uniforms.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow {

const ProcessorInfo& EntryExitPoints::processorInfo() {
  static const ProcessorInfo info{
      "EntryExitPoints",
      "Entry Exit Points",
      "raycasting",
      "Computes, per pixel, where the camera ray enters and leaves the volume's bounding box: "
      "texture-space positions plus the ray distance t from the ray origin (the eye, or the near "
      "plane for orthographic cameras), which fixes the global sample phase. The box is "
      "intersected analytically in a compute shader, so a camera inside the volume is handled "
      "exactly: rays then enter on the near plane.",
      false,
      true};
  return info;
}

EntryExitPoints::EntryExitPoints()
    : camera("camera", "Camera", Camera{}, "The view; link it to the ray caster's camera."),
      imageSize("imageSize", "Image size", glm::ivec2(512), glm::ivec2(1), glm::ivec2(16384),
                "Width and height of the entry/exit images (and so of the rendering).") {
  addPort(volume);
  addPort(entry);
  addPort(exit);
  addProperty(camera);
  addProperty(imageSize);
}

void EntryExitPoints::process(EvaluationContext& ctx) {
  auto vol = volume.require();
  ctx.get<gl::Context>().makeCurrent();
  auto program = ctx.get<gl::ShaderCache>().compute("entry_exit_points.comp");
  const glm::ivec2 size = imageSize.get();
  const double aspect = static_cast<double>(size.x) / size.y;
  auto entryTex =
      std::make_shared<gl::Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(size, 1), GL_NEAREST);
  auto exitTex =
      std::make_shared<gl::Texture>(GL_TEXTURE_2D, GL_RGBA32F, glm::ivec3(size, 1), GL_NEAREST);
  gl::setCameraUniforms(*program, camera.get(), aspect);
  const glm::dmat4 worldToTexture = glm::inverse(vol->textureToWorld());
  glProgramUniformMatrix4dv(program->id(), program->location("worldToTexture"), 1, GL_FALSE,
                            &worldToTexture[0][0]);
  entryTex->bindImage(0, GL_WRITE_ONLY);
  exitTex->bindImage(1, GL_WRITE_ONLY);
  program->dispatchCovering(glm::ivec3(size, 1), glm::ivec3(8, 8, 1));
  glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
  auto layout = std::make_shared<ViewLayout>();
  layout->tileSize = size;
  layout->cameras = {camera.get()};
  auto entryImg = gl::imageFromTexture(entryTex, PixelFormat::RGBA32F);
  auto exitImg = gl::imageFromTexture(exitTex, PixelFormat::RGBA32F);
  entryImg->setViewLayout(layout);
  exitImg->setViewLayout(layout);
  entry.setData(entryImg);
  exit.setData(exitImg);
}

}  // namespace voxflow

#include "raycasting/entry_exit_points.hpp"

#include "voxflow/core/error.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/camera_uniforms.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/entry_exit.hpp"
#include "voxflow/gl/image_texture.hpp"
#include "voxflow/gl/objects.hpp"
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
    : camera("camera", "Camera", Camera::fitVolume(),
             "The view; link it to the ray caster's camera. The default, fit: volume, frames the "
             "volume whole (viewDirection, azimuth, elevation and distance turn and move it); "
             "lookFrom and lookTo place it explicitly."),
      imageSize("imageSize", "Image size", glm::ivec2(512), glm::ivec2(1), glm::ivec2(16384),
                "Width and height of the entry/exit images (and so of the rendering).") {
  addPort(volume);
  addPort(geometryDepth);
  addPort(entry);
  addPort(exit);
  addProperty(camera);
  addProperty(imageSize);
}

void EntryExitPoints::process(EvaluationContext& ctx) {
  auto vol = volume.require();
  auto& glctx = ctx.get<gl::Context>();
  const glm::ivec2 size = imageSize.get();
  const double aspect = static_cast<double>(size.x) / size.y;
  const Volume::Sphere sphere = vol->boundingSphere();
  const Camera view = withErrorContext(camera.errorContext(), [&] {
    return camera.get().placedAround(sphere.centre, sphere.radius, aspect);
  });
  auto layout = std::make_shared<ViewLayout>();
  layout->tileSize = size;
  layout->cameras = {view};
  auto depth = geometryDepth.data();
  if (!depth) {
    if (const gl::EntryExitImages* same = cache_.find(*vol, *layout, glctx)) {
      entry.setData(same->entry);
      exit.setData(same->exit);
      return;
    }
  } else if (!depth->hasDepth() || depth->size() != size) {
    throw Error("geometryDepth must be an image of " + std::to_string(size.x) + "x" +
                std::to_string(size.y) + " with depth, got " + std::to_string(depth->size().x) +
                "x" + std::to_string(depth->size().y) +
                (depth->hasDepth() ? "" : " without depth"));
  }
  glctx.makeCurrent();
  withErrorContext(imageSize.errorContext(), [&] {
    gl::checkTextureLimits(GL_TEXTURE_2D, {size, 1});
  });
  gl::ShaderDefines defines;
  if (depth) {
    defines["GEOMETRY_DEPTH"] = "1";
    if (!depthTexture_ || depthContext_ != glctx.identity() ||
        depthTexture_->size() != glm::ivec3(size, 1)) {
      depthContext_ = glctx.identity();
      depthTexture_ =
          std::make_shared<gl::Texture>(GL_TEXTURE_2D, GL_R32F, glm::ivec3(size, 1), GL_NEAREST);
    }
    depthTexture_->upload(GL_RED, GL_FLOAT, depth->depth().data());
    depthTexture_->bind(gl::binding::TEX_GEOMETRY_DEPTH);
  }
  // A view-parallel run: the one view is rank 0's (docs/distributed.md).
  const auto share = distributed::viewShareOf(ctx);
  if (share.ranks > 1) defines["VIEW_SUBSET"] = "1";
  auto program = ctx.get<gl::ShaderCache>().compute("entry_exit_points.comp", defines);
  gl::setCameraUniforms(*program, view, aspect);
  auto images =
      gl::dispatchEntryExitPoints(*program, *vol, size, layout, {share.rank, share.ranks});
  if (depth) {
    glBindTextureUnit(0, 0);
  } else {
    cache_.store(*vol, *layout, glctx, images);  // depth-limited images change with the host's
  }
  entry.setData(images.entry);
  exit.setData(images.exit);
}

}  // namespace voxflow

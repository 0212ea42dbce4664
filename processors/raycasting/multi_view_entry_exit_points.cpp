#include "raycasting/multi_view_entry_exit_points.hpp"

#include <cmath>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/gl/bindings.hpp"
#include "voxflow/gl/entry_exit.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"
#include "voxflow/lookingglass/calibration.hpp"

namespace voxflow {

// The device option besides the presets (the option list is the preset table's, so a string).
constexpr const char* kCustomDevice = "custom";

const ProcessorInfo& MultiViewEntryExitPoints::processorInfo() {
  static const ProcessorInfo info{
      "MultiViewEntryExitPoints",
      "Multi-View Entry Exit Points",
      "raycasting",
      "Entry and exit points of the volume's bounding box for all views of a light-field camera "
      "in one compute dispatch, written straight into a quilt: cols x rows tiles of tileSize, "
      "tile (col, row) holding view row * cols + col, row 0 at the bottom (docs/conventions.md "
      "§5). Each view "
      "has its own eye on the baseline and an off-axis frustum sheared to the shared "
      "focal-plane window. As for EntryExitPoints, the box is intersected analytically in double "
      "precision, so eyes inside the volume are handled exactly (rays enter on the near plane), "
      "and w is the distance from the view's own eye, the origin of its global sample phase. "
      "Any ray caster fed with these images renders the whole quilt in one dispatch.",
      false,
      true};
  return info;
}

MultiViewEntryExitPoints::MultiViewEntryExitPoints()
    : lightFieldCamera("lightFieldCamera", "Light-field camera", LightFieldCamera{},
                       "Centre camera, views (cols x rows), parallax, spread and focal distance."),
      tileSize("tileSize", "Tile size", glm::ivec2(256), glm::ivec2(1), glm::ivec2(8192),
               "Width and height of one view's tile; the quilt is cols x rows tiles."),
      device(
          "device", "Looking Glass device",
          [] {
            std::vector<OptionProperty::Option> o{
                {kCustomDevice, "lightFieldCamera and tileSize as given"}};
            for (const auto& p : lookingglass::devicePresets()) o.push_back({p.id, p.name});
            return o;
          }(),
          kCustomDevice,
          "Render for a Looking Glass panel: its view count (a horizontal array), view cone, "
          "vertical field of view (14 degrees) and quilt tiles replace those of "
          "lightFieldCamera and tileSize; the centre camera's position and focal point stay."),
      quiltScale("quiltScale", "Quilt scale", 1.0, 0.01, 4.0,
                 "With a device: its standard tile size times this (for previews).") {
  addPort(volume);
  addPort(entry);
  addPort(exit);
  addProperty(lightFieldCamera);
  addProperty(tileSize);
  addProperty(device);
  addProperty(quiltScale);
}

LightFieldCamera MultiViewEntryExitPoints::effectiveCamera() const {
  if (device.get() == kCustomDevice) return lightFieldCamera.get();
  return lookingglass::deviceCamera(lookingglass::devicePreset(device.get()),
                                    lightFieldCamera.get().centre);
}

glm::ivec2 MultiViewEntryExitPoints::effectiveTileSize() const {
  if (device.get() == kCustomDevice) return tileSize.get();
  const glm::dvec2 t =
      glm::dvec2(lookingglass::devicePreset(device.get()).quilt.tileSize()) * quiltScale.get();
  return glm::max(glm::ivec2(glm::round(t)), glm::ivec2(1));
}

void MultiViewEntryExitPoints::process(EvaluationContext& ctx) {
  auto vol = volume.require();
  LightFieldCamera lf = effectiveCamera();
  const glm::ivec2 tile = effectiveTileSize();
  auto layout = std::make_shared<ViewLayout>();
  layout->tiles = {lf.cols, lf.rows};
  layout->tileSize = tile;
  // A device's views have its aspect whatever the tile's shape (the 16" gen3's 16:9 views in
  // square tiles).
  if (device.get() != kCustomDevice) {
    layout->viewAspect = lookingglass::devicePreset(device.get()).quilt.aspect;
  }
  // A centre camera with fit: volume is placed around the volume before the views spread.
  const Volume::Sphere sphere = vol->boundingSphere();
  lf.centre = withErrorContext(lightFieldCamera.errorContext(), [&] {
    return lf.centre.placedAround(sphere.centre, sphere.radius, layout->aspect());
  });
  const glm::ivec2 size = layout->imageSize();
  auto& glctx = ctx.get<gl::Context>();
  glctx.makeCurrent();
  try {
    gl::checkTextureLimits(GL_TEXTURE_2D, {size, 1});
  } catch (const Error& e) {
    throw Error(
        "the quilt of " + std::to_string(layout->tiles.x) + " x " +
            std::to_string(layout->tiles.y) + " tiles of " + std::to_string(tile.x) + " x " +
            std::to_string(tile.y) + " pixels: " + e.message() +
            "; use smaller tiles (tileSize, or quiltScale with a device) or fewer views",
        device.get() == kCustomDevice ? tileSize.errorContext() : quiltScale.errorContext());
  }
  // Per view: eye and near, forward and far, right, up, half extent and shift (the shader's
  // ViewCameras layout).
  std::vector<double> params;
  params.reserve(static_cast<std::size_t>(lf.viewCount()) * 20);
  const double aspect = layout->aspect();
  for (int v = 0; v < lf.viewCount(); ++v) {
    const Camera c = lf.view(v);
    layout->cameras.push_back(c);
    const glm::dvec3 f = c.forward();
    const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
    const glm::dvec3 u = glm::cross(r, f);
    const double h = std::tan(0.5 * glm::radians(c.fovY));
    const double p[20] = {c.lookFrom.x, c.lookFrom.y, c.lookFrom.z, c.nearPlane, f.x,        f.y,
                          f.z,          c.farPlane,   r.x,          r.y,         r.z,        0.0,
                          u.x,          u.y,          u.z,          0.0,         h * aspect, h,
                          c.shift.x,    c.shift.y};
    params.insert(params.end(), p, p + 20);
  }
  if (const gl::EntryExitImages* same = cache_.find(*vol, *layout, glctx)) {
    entry.setData(same->entry);
    exit.setData(same->exit);
    return;
  }
  // A view-parallel run: only this rank's views (docs/distributed.md).
  const auto share = distributed::viewShareOf(ctx);
  gl::ShaderDefines defines{{"MULTI_VIEW", "1"}};
  if (share.ranks > 1) defines["VIEW_SUBSET"] = "1";
  auto program = ctx.get<gl::ShaderCache>().compute("entry_exit_points.comp", defines);
  gl::Buffer cameras(params.size() * sizeof(double), params.data());
  cameras.bindBase(GL_SHADER_STORAGE_BUFFER, gl::binding::SSBO_VIEW_CAMERAS);
  program->set("tiles", layout->tiles);
  program->set("tileSize", tile);
  auto images =
      gl::dispatchEntryExitPoints(*program, *vol, size, layout, {share.rank, share.ranks});
  cache_.store(*vol, *layout, glctx, images);
  entry.setData(images.entry);
  exit.setData(images.exit);
}

}  // namespace voxflow

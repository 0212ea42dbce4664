#include "raycasting/volume_raycaster.hpp"

namespace voxflow {

const ProcessorInfo& VolumeRaycaster::processorInfo() {
  static const ProcessorInfo info{
      "VolumeRaycaster",
      "Volume Raycaster",
      "raycasting",
      "Brute-force direct volume rendering: marches each ray from its entry to its exit point "
      "with samples at t_k = k * dt from the ray origin (the global sample phase, dt = smallest "
      "voxel spacing / samplingRate), trilinear sampling, exact opacity correction "
      "alpha = 1 - exp(-sigma * dt), front-to-back premultiplied compositing and early ray "
      "termination. Optional Blinn-Phong shading with a headlight and central-difference "
      "gradients is compiled in only when enabled; a zero gradient shades as unlit. NaN voxels "
      "are transparent. The reference all accelerated ray casters must match.",
      false,
      true};
  return info;
}

VolumeRaycaster::VolumeRaycaster()
    : traversalStatistics("traversalStatistics", "Traversal statistics", false,
                          "Also write the statistics image, the samples each ray took (compiles "
                          "a shader variant that counts; off, the shader carries no counter).",
                          InvalidationLevel::Resources) {
  addPort(brickInfo);
  addPort(statistics);
  addProperty(traversalStatistics);
}

void VolumeRaycaster::process(EvaluationContext& ctx) {
  const bool counting = traversalStatistics.get();
  gl::ShaderDefines defines;
  if (counting) defines["TRAVERSAL_STATISTICS"] = "1";
  Dispatch d = prepareDispatch(ctx, "volume_raycaster.comp", defines, brickInfo.data());
  finishDispatch(d, counting, statistics);
}

}  // namespace voxflow

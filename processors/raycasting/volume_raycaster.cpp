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

VolumeRaycaster::VolumeRaycaster() {
  addPort(brickInfo);
}

void VolumeRaycaster::process(EvaluationContext& ctx) {
  finishDispatch(prepareDispatch(ctx, "volume_raycaster.comp", {}, brickInfo.data()));
}

}  // namespace voxflow

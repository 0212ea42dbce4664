#pragma once
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {

// The brute-force ray caster of docs/conventions.md §5: marches every ray from entry to exit.
class VolumeRaycaster : public RaycasterBase {
 public:
  VolumeRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "Optional, with volumeSampling: pool: only its active bricks are uploaded (the others are "
      "transparent, which the transfer function makes them anyway).",
      true};
};

}  // namespace voxflow

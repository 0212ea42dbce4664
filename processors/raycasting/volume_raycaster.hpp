#pragma once
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {

// The brute-force ray caster of docs/conventions.md §5: marches every ray from entry to exit.
class VolumeRaycaster : public RaycasterBase, public SampleCounting {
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
  DataOutport<Image> statistics{
      "statistics",
      "With traversalStatistics on: per pixel, R = samples taken, G = B = 0, A = 1 (RGBA32F; "
      "export as EXR to keep the counts)."};

  BoolProperty traversalStatistics;

  BoolProperty& countingProperty() override { return traversalStatistics; }
  DataOutport<Image>& statisticsPort() override { return statistics; }
  int samplesChannel() const override { return 0; }
};

}  // namespace voxflow

#pragma once
#include <array>
#include <cstdint>
#include <memory>

#include "voxflow/ess/octree.hpp"
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {
namespace gl {
class Buffer;
class BufferTexture;
}  // namespace gl

// Empty-space skipping over an octree of the ESS brick grid (thesis §5.3): each ray walks the
// octree front to back, skips inactive nodes whole and marches active leaves with the global
// sample phase, so its samples are the brute-force ray caster's minus those that cannot
// contribute.
class OctreeRaycaster : public RaycasterBase, public SampleCounting {
 public:
  OctreeRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "ESS info (from ESSInfoGenerator, with the same transfer function): the octree's leaves "
      "are its bricks."};
  DataOutport<Image> statistics{
      "statistics",
      "With traversalStatistics on: per pixel, R = octree nodes visited, G = samples taken, B = "
      "active leaves marched, A = 1 (RGBA32F; export as EXR to keep the counts)."};

  BoolProperty traversalStatistics;
  FloatProperty marchAboveOccupancy;
  FloatProperty marchNodesAboveOccupancy;

  BoolProperty& countingProperty() override { return traversalStatistics; }
  DataOutport<Image>& statisticsPort() override { return statistics; }
  int samplesChannel() const override { return 1; }
  double traversalLoopIterations(const Volume& vol, const ess::BrickInfo* info) const override;

  // Of the last process(): octree levels and nodes, and the bytes of its flags on the GPU.
  int octreeLevels() const { return layout_.levels(); }
  std::size_t octreeNodes() const { return layout_.nodeCount; }

 private:
  ess::OctreeLayout layout_;
  std::shared_ptr<gl::Buffer> nodes_;
  std::shared_ptr<gl::BufferTexture> nodeTexels_;   // nodes_ for texelFetch, one byte a node
  std::array<std::uint64_t, 2> nodesKey_ = {0, 0};  // identities: brick info, context
  double nodesMarchShare_ = -1.0;                   // marchNodesAboveOccupancy of the flags
};

}  // namespace voxflow

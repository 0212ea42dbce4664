#pragma once
#include <memory>

#include "voxflow/bvh/bvh.hpp"
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {
namespace gl {
class Buffer;
class BufferTexture;
}  // namespace gl

// Empty-space skipping with clustered boxes (thesis chapter 6): the active bricks of the ESS
// info are clustered into disjoint boxes, and each ray marches only inside the boxes it crosses,
// front to back. It finds them by walking the brick grid's cell codes (traversal: grid, the
// default) or through a binned-SAH BVH over the boxes (frontier, restart).
class BvhRaycaster : public RaycasterBase, public SampleCounting {
 public:
  BvhRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "ESS info (from ESSInfoGenerator, with the same transfer function): its active bricks are "
      "the BVH's leaves."};
  DataOutport<Image> statistics{
      "statistics",
      "With traversalStatistics on: per pixel, R = boxes entered, G = traversal steps (BVH "
      "nodes visited, or with traversal: grid the boxes and empty nodes crossed), B = samples "
      "taken, A = 1 (RGBA32F; export as EXR to keep the counts)."};

  enum class Clustering { Runs, GreedyCubes, Off };
  EnumProperty<Clustering> clustering;
  enum class Traversal { Frontier, Restart, Grid };
  EnumProperty<Traversal> traversal;
  IntProperty nodeWidth;
  IntProperty queueEntries;
  IntProperty maxLeafBoxes;
  BoolProperty traversalStatistics;
  FloatProperty marchAboveOccupancy;
  FloatProperty marchNodesAboveOccupancy;

  BoolProperty& countingProperty() override { return traversalStatistics; }
  DataOutport<Image>& statisticsPort() override { return statistics; }
  int samplesChannel() const override { return 2; }

  // Of the last rebuild (a new brick info or clustering setting).
  struct Statistics {
    std::size_t activeBricks = 0;
    std::size_t clusteredBricks = 0;  // active bricks and the bricks of nodes marched whole
    std::size_t boxes = 0;
    std::size_t nodes = 0;  // of the tree traversed (wide nodes with the frontier traversal;
                            // the grid traversal's cells)
    int depth = 0;          // of the tree (the grid traversal: its octree's levels)
    double clusterMs = 0;
    double buildMs = 0;
  };
  const Statistics& bvhStatistics() const { return stats_; }

  // The most loop iterations one traversal step may run (glsl/bvh_raycaster.comp: a step is one
  // pass of a traversal loop, with its inner loops and the box it may lead to), and the steps a
  // ray is always given: the loop-limit budget reserves that many (docs/design-decisions.md).
  int iterationsPerStep() const;
  static constexpr int kLeastSteps = 16;

 protected:
  double traversalLoopIterations(const Volume& vol, const ess::BrickInfo* info) const override;

 private:
  Statistics stats_;
  std::shared_ptr<gl::Buffer> nodes_, boxes_;
  std::shared_ptr<gl::BufferTexture> nodeTexels_;  // nodes_ for texelFetch (frontier, grid)
  std::uint64_t builtFor_ = 0;                     // identities: brick info, context
  std::uint64_t builtOn_ = 0;
  std::string builtWith_;  // clustering, traversal, width, leaf size and node share
};

}  // namespace voxflow

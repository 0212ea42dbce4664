#pragma once
#include <future>
#include <memory>

#include "voxflow/core/background.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/ess/brick_info.hpp"

namespace voxflow {

// Bricks a volume and flags the bricks a transfer function can see (ESS info, thesis §5.3).
class ESSInfoGenerator : public Processor {
 public:
  ESSInfoGenerator();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<Volume> volume{"volume", "The volume to brick."};
  DataOutport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "Per-brick value ranges and bitmasks, and the active flags for the transfer function."};

  IntProperty brickSize;
  IntProperty bins;
  TransferFunctionProperty transferFunction;
  IntProperty transferFunctionResolution;

  // How often the voxels were read (a transfer-function change must not read them).
  int voxelPasses() const { return voxelPasses_; }
  // Whether the last statistics came from the volume's BlockRanges (a sparse file's topology,
  // or the ranges the ranks of a distributed run merged), not from its voxels.
  bool statisticsFromFileTopology() const { return fromBlockRanges_; }
  double lastVoxelPassMs() const { return voxelPassMs_; }
  double lastActiveFlagsMs() const { return activeMs_; }
  // Bricks whose voxels the last process() found changed (all of them for a first volume).
  std::size_t lastChangedBricks() const { return changedBricks_; }
  // Frames whose info was computed ahead, while the previous frame rendered.
  int lookaheadHits() const { return lookaheadHits_; }

 private:
  std::shared_ptr<const ess::BrickStatistics> stats_;
  std::shared_ptr<const Volume> keepVolume_;
  std::shared_ptr<ess::BrickInfo> last_;  // what the outport publishes
  int voxelPasses_ = 0;
  bool fromBlockRanges_ = false;
  double voxelPassMs_ = 0.0;
  double activeMs_ = 0.0;
  std::size_t changedBricks_ = 0;
  void startLookahead(const std::shared_ptr<const Volume>& vol,
                      const std::vector<std::uint64_t>& mask, ess::BrickInfo& info);
  FrameLookahead<ess::BrickInfo> lookahead_;
  int lookaheadHits_ = 0;
};

}  // namespace voxflow

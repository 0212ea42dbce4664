#pragma once
#include <functional>
#include <future>
#include <memory>
#include <utility>
#include <vector>

#include "voxflow/core/background.hpp"
#include "voxflow/lightfield/brick_schedule.hpp"
#include "voxflow/raycasting/raycaster_base.hpp"

namespace voxflow {
namespace gl {
class Buffer;
}  // namespace gl

// The brick-based light-field ray caster (the thesis's LFDVR, §5.3): one brick at a time is ray
// cast into all views before the next, into per-view sub-buffers that are composited front to
// back at the end.
class BrickLightFieldRaycaster : public RaycasterBase {
 public:
  BrickLightFieldRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;
  // A brick pass loops over one brick's samples only.
  double longestSampleRun(const Volume& vol, const ess::BrickInfo* info) const override;
  // Over ranks it renders the passes of its piece's bricks alone: its samples are owned by
  // bricks (docs/distributed.md).
  bool ownsSamplesByBrick() const override { return true; }

  FloatProperty subBufferGrowth;
  // How jobs (one brick in one view) are grouped into GPU dispatches.
  enum class PassPlan { ByView, ByBrick, OneBrickEach };
  EnumProperty<PassPlan> passPlan;

  DataInport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "ESS info (from ESSInfoGenerator, with the same transfer function): its active bricks are "
      "the units of work."};

  // Of the last process().
  struct Statistics {
    int views = 0;
    std::size_t activeBricks = 0;
    std::size_t brickProjections = 0;        // bricks on screen, summed over views
    std::size_t subBuffers = 0;              // summed over views
    std::size_t passes = 0;                  // brick-pass dispatches (lightfield::planPasses)
    std::size_t subBufferBytes = 0;          // the sub-buffer atlas
    std::size_t oneBufferPerBrickBytes = 0;  // what one sub-buffer per brick projection would take
    std::size_t residentBricks = 0;          // in the brick pool (volumeSampling: pool)
    std::size_t uploadedBricks = 0;          // sent to the brick pool this frame
    std::size_t uploadedBytes = 0;
    bool streamed = false;        // only changed and newly resident bricks
    double uploadMs = 0;          // CPU: filling and issuing the brick uploads
    double scheduleMs = 0;        // CPU: render lists and sub-buffers
    bool scheduledAhead = false;  // made while the previous frame rendered
    bool scheduleReused = false;  // the last frame's: the same bricks, volume, views and settings
    double bricksMs = 0;          // GPU (waited for): the per-brick passes
    double compositeMs = 0;
  };
  const Statistics& statistics() const { return stats_; }

 private:
  // process()'s stages.
  std::shared_ptr<const lightfield::BrickSchedule> scheduleFor(const ess::BrickInfo& info,
                                                               const Volume& vol,
                                                               const ViewLayout& layout,
                                                               bool& madeAhead);
  void renderBricks(const Dispatch& d, const ess::BrickInfo& info,
                    const std::vector<glm::ivec4>& jobs, const std::vector<std::int32_t>& chunks,
                    const std::vector<std::uint32_t>& jobOffsets,
                    const std::vector<glm::ivec4>& passes, const gl::Buffer& atlas,
                    const std::function<void(const std::string&)>& progress) const;
  // The composite pass over each view's sub-buffers; tileRanges/tileEntries list, per 4 x 4
  // pixel tile of each view, the sub-buffers that touch it in compositing order.
  void composite(EvaluationContext& ctx, const Dispatch& d, const ViewLayout& layout,
                 const std::vector<glm::ivec4>& table, const std::vector<glm::ivec2>& tileRanges,
                 const std::vector<std::int32_t>& tileEntries, const gl::Buffer& atlas);
  void logStatistics(EvaluationContext& ctx) const;

  Statistics stats_;
  struct Lookahead {
    std::uint64_t info = 0;  // the identity of the frame's BrickInfo it was made for
    glm::dmat4 textureToWorld{1.0};
    ViewLayout layout;
    double growth = 0.0;
    lightfield::PassOrder order = lightfield::PassOrder::View;
    std::shared_ptr<const lightfield::BrickSchedule> schedule;
  };
  lightfield::PassOrder passOrder() const;
  FrameLookahead<Lookahead> lookahead_;
  // The last frame's schedule, pass plan and job lists, and what they were made for: a frame
  // with the same brick info, volume placement, views and settings reuses them.
  struct FrameLists;
  std::shared_ptr<const FrameLists> lastLists_;
};

}  // namespace voxflow

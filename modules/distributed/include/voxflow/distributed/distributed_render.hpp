#pragma once
// The service a run over several ranks provides (EvaluationContext::get<DistributedRender>(),
// docs/distributed.md). A ray caster that finds it renders only the samples of its rank's piece
// of the volume into a partial image and hands that to composite(); the root rank receives the
// picture, the others nothing, and only the root writes exports. Without the service nothing
// changes: one process renders every sample.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/distributed/compositing.hpp"
#include "voxflow/distributed/partition.hpp"

namespace voxflow::distributed {

// A rank's partial image and what compositing it needs.
struct PartialImage {
  std::vector<float> rgba;  // premultiplied, no background, 4 floats a pixel
  glm::ivec2 size{0};
  std::shared_ptr<const Image> entry, exit;  // the ray caster's entry and exit points
  const KdPartition* partition = nullptr;
  glm::vec4 background{0.0f};  // premultiplied, behind the picture
  float ertThreshold = 1.0f;   // the ray caster's early termination
  PixelFormat format = PixelFormat::RGBA32F;
};

// What one rank did, for `run`'s table and `bench` (summed over its renders).
struct RankStatistics {
  int rank = 0;
  long long bricks = 0;        // bricks of its pieces
  long long activeBricks = 0;  // of those, active for the transfer function
  int renders = 0;
  int frames = 0;             // whole frames rendered alone (frame-parallel runs)
  long long volumeBytes = 0;  // the most GPU volume storage of one render (texture or pool)
  double renderMs = 0.0;      // its partial images, dispatch to read-back
  double compositeMs = 0.0;   // exchange, compositing and gathering
  long long bytesSent = 0;    // to other ranks
  long long fileBytes = -1;   // voxel bytes read from the volume's file; -1: read whole
  int views = 0;              // views rendered (view-parallel runs), summed over its renders
};

class DistributedRender {
 public:
  virtual ~DistributedRender() = default;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;
  bool isRoot() const { return rank() == 0; }

  // Collective (every rank calls it, in the same order): the composited picture in
  // partial.format on the root, null elsewhere.
  virtual std::shared_ptr<Image> composite(const PartialImage& partial) = 0;

  // View-parallel runs (voxflow-mpi --parallel views): every rank renders the whole volume,
  // but only the views v of a multi-view image with ownsView(v); the entry/exit points of other
  // views miss the volume. gatherViews() then assembles each view from its rank on the root.
  bool splitsViews() const { return splitsViews_; }
  void setSplitsViews(bool on) { splitsViews_ = on; }
  bool ownsView(int view) const { return view % ranks() == rank(); }
  // Collective: the picture on the root, each view's pixels from the rank that owns it (by the
  // image's ViewLayout; one view is rank 0's); null elsewhere.
  virtual std::shared_ptr<Image> gatherViews(const Image& rendered);
  // A ray caster's record of one view-parallel render: its views and the render's time.
  void recordViews(int views, double ms);

  // Collective: the sum of `value` over the ranks, on every rank (bench's sample counts, each
  // rank's of its own piece or views).
  virtual double sumOverRanks(double value);

  // Whether combineRanges() can merge what the ranks found: then VolumeSource reads a volume
  // whose format allows it on demand, each rank only the parts it needs (docs/distributed.md).
  virtual bool combinesRanges() const { return false; }
  // Collective: every rank's block ranges (per block, empty as +inf, -inf), data range and
  // count of non-finite voxels merged, by min, max and sum, on every rank.
  virtual void combineRanges(std::vector<float>& blockMin, std::vector<float>& blockMax,
                             double& min, double& max, std::uint64_t& nonFinite);

  // A ray caster's record of one partial render: its piece's bricks, how many are active, the
  // bytes of the volume it holds on the GPU, and the time from dispatch to read-back.
  void recordRender(long long bricks, long long activeBricks, std::size_t volumeBytes, double ms);
  // Whole frames a rank rendered by itself (voxflow-mpi --parallel frames).
  void recordFrames(int frames) { stats_.frames += frames; }
  // The voxel bytes this rank read from its volume's file on demand (the most of its renders).
  void recordFileBytes(long long bytes) { stats_.fileBytes = std::max(stats_.fileBytes, bytes); }
  const RankStatistics& statistics() const { return stats_; }

 protected:
  RankStatistics stats_;
  bool splitsViews_ = false;
};

// Of a view-parallel run's service in `ctx`: this rank and the rank count; else {0, 1} (every
// view). What the entry/exit-point processors pass to gl::dispatchEntryExitPoints.
struct ViewShareOfRank {
  int rank = 0;
  int ranks = 1;
};
ViewShareOfRank viewShareOf(EvaluationContext& ctx);

// The picture from every rank's partial (`partials[r]` from rank r, all of partial's size), as
// the root assembles it: what a transport-free test composites too.
std::shared_ptr<Image> compositeAll(const std::vector<std::vector<float>>& partials,
                                    const PartialImage& like);

// A table of the ranks' statistics (one row each), for the CLI; `views`: of a view-parallel
// run (views, render, gathering and bytes sent).
std::string formatStatistics(const std::vector<RankStatistics>& ranks, bool views = false);

// The pixels of the views `rank` of `ranks` owns in an image of `layout` (all of a 1x1 layout
// for rank 0), tile by tile in view order, each tile's rows bottom up: what a rank sends and the
// root unpacks.
std::vector<PixelRect> ownedViewRects(const ViewLayout& layout, int rank, int ranks);

}  // namespace voxflow::distributed

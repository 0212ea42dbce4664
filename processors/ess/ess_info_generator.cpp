#include "ess/ess_info_generator.hpp"

#include <chrono>
#include <cstdio>

#include "voxflow/core/background.hpp"
#include "voxflow/core/evaluator.hpp"

namespace voxflow {

const ProcessorInfo& ESSInfoGenerator::processorInfo() {
  static const ProcessorInfo info{
      "ESSInfoGenerator",
      "ESS Info Generator",
      "ess",
      "Splits the volume into bricks (any volume size; the far bricks may be partial) and "
      "computes per brick the range and a bitmask of the normalised values its trilinear "
      "samples can take, in one multithreaded pass over the voxels. Each 2x2x2 cell a sample "
      "inside the brick can read (the brick plus a one-voxel apron) sets every bin between its "
      "minimum and maximum, so the test is conservative. The transfer function gives a "
      "'contributes' bitmask (bins with alpha > 0, widened by one LUT texel as the GL ray "
      "casters sample it); a brick is active when the two share a bit. A new volume of the "
      "same size, format and value range (the next frame of a sequence) re-reads only the "
      "bricks whose voxels changed, and BrickInfo lists them. Changing only the "
      "transfer function recomputes the active flags without touching a voxel.",
      false,
      false};
  return info;
}

ESSInfoGenerator::ESSInfoGenerator()
    : brickSize("brickSize", "Brick size", 8, 4, 256,
                "Voxels per brick side. 8 is fastest for the octree and BVH ray casters on the "
                "peer-bench volumes, sparse and dense (the octree marches whole nodes that "
                "active bricks fill; docs/performance.md); the light-field caster does best at "
                "32-64 (the thesis), so set it there."),
      bins("bins", "Value bins", 64, 64, 4096,
           "Bins of the per-brick value bitmask over the normalised range; a multiple of 64."),
      transferFunction("transferFunction", "Transfer function", defaultTransferFunction(),
                       "The ray caster's transfer function (link it)."),
      transferFunctionResolution("transferFunctionResolution", "TF resolution", 1024, 2, 65536,
                                 "The ray caster's LUT size (link it): the contributes test "
                                 "widens each bin by one LUT texel.") {
  addPort(volume);
  addPort(brickInfo);
  addProperty(brickSize);
  addProperty(bins);
  addProperty(transferFunction);
  addProperty(transferFunctionResolution);
}

namespace {
// Whether `next`'s statistics can be updated from `previous`'s (only changed bricks re-read).
bool sameVoxelLayout(const Volume& previous, const Volume& next) {
  return next.dimensions() == previous.dimensions() && next.format() == previous.format() &&
         next.valueRange().min == previous.valueRange().min &&
         next.valueRange().max == previous.valueRange().max;
}
}  // namespace

void ESSInfoGenerator::process(EvaluationContext& ctx) {
  using Clock = std::chrono::steady_clock;
  auto vol = volume.require();
  if (bins.get() % 64 != 0) {
    throw Error("bins must be a multiple of 64, got " + std::to_string(bins.get()),
                bins.errorContext());
  }
  const auto mask = ess::contributesMask(
      transferFunction.resolvedFor(vol->valueRange().min, vol->valueRange().max), bins.get(),
      transferFunctionResolution.get());
  // A frame whose info the lookahead made while the previous frame rendered.
  {
    std::shared_ptr<ess::BrickInfo> ahead = lookahead_.take([&](const ess::BrickInfo& a) {
      return a.volume == vol->identity() && a.visibleBins == mask &&
             a.stats->brickSize == brickSize.get() && a.stats->bins == bins.get();
    });
    if (ahead) {
      stats_ = ahead->stats;
      keepVolume_ = vol;
      ++voxelPasses_;
      ++lookaheadHits_;
      changedBricks_ = ahead->allChanged ? stats_->brickCount() : ahead->changedBricks.size();
      voxelPassMs_ = 0.0;
      activeMs_ = 0.0;
      if (ctx.log) {
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "ESS: %zu bricks of %d^3, %zu active, %zu changed; computed while the "
                      "previous frame rendered",
                      stats_->brickCount(), stats_->brickSize, ahead->activeCount, changedBricks_);
        ctx.log(buf);
      }
      startLookahead(vol, mask, *ahead);
      last_ = ahead;
      brickInfo.setData(ahead);
      return;
    }
  }
  std::vector<std::uint32_t> changed;
  bool allChanged = false;
  const std::uint64_t changedSince = keepVolume_ ? keepVolume_->identity() : 0;
  if (!stats_ || !keepVolume_ || keepVolume_->identity() != vol->identity() ||
      stats_->brickSize != brickSize.get() || stats_->bins != bins.get()) {
    const auto t0 = Clock::now();
    // (A volume whose voxels stay in its file, read in parts over ranks, is never compared voxel
    // by voxel: that would read all of it. Its block ranges give its statistics.)
    const bool sameLayout = stats_ && keepVolume_ && stats_->brickSize == brickSize.get() &&
                            stats_->bins == bins.get() && sameVoxelLayout(*keepVolume_, *vol) &&
                            !vol->readsOnDemand() && !keepVolume_->readsOnDemand();
    if (sameLayout) {
      // A new frame of a sequence (or any new volume of the same layout): only the bricks
      // whose voxels changed are re-read, and consumers learn which they are.
      stats_ = ess::updateBrickStatistics(*keepVolume_, *stats_, *vol, changed);
    } else {
      // A sparse file's own topology gives the ranges without a pass over the voxels.
      stats_ = ess::statisticsFromBlockRanges(*vol, brickSize.get(), bins.get());
      fromBlockRanges_ = stats_ != nullptr;
      if (!stats_) stats_ = ess::computeBrickStatistics(*vol, brickSize.get(), bins.get());
      allChanged = true;
    }
    voxelPassMs_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    keepVolume_ = vol;  // the next frame's changed bricks are found against its voxels
    ++voxelPasses_;
    changedBricks_ = allChanged ? stats_->brickCount() : changed.size();
  } else {
    changedBricks_ = 0;
  }
  const auto t1 = Clock::now();
  auto info = std::make_shared<ess::BrickInfo>();
  info->stats = stats_;
  info->changedBricks = std::move(changed);
  info->allChanged = allChanged;
  info->volume = vol->identity();
  info->visibleBins = mask;
  info->madeBy = identifier();
  if (!allChanged) info->changedSince = changedSince;
  // When only this processor and its outport still hold the previous flags, their buffer is
  // reused (a fresh 16 M-entry buffer costs more in page faults than the test itself).
  if (last_ && last_.use_count() == 2 && last_->active.size() == stats_->brickCount()) {
    info->active = std::move(last_->active);
  }
  ess::activeBricks(*stats_, mask, info->active);
  for (std::uint8_t a : info->active) info->activeCount += a;
  activeMs_ = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  if (ctx.log) {
    char buf[200];
    std::snprintf(
        buf, sizeof buf,
        "ESS: %zu bricks of %d^3, %zu active (%.1f%%), %zu changed; %s %.1f ms, TF test "
        "%.2f ms",
        stats_->brickCount(), stats_->brickSize, info->activeCount,
        100.0 * static_cast<double>(info->activeCount) /
            static_cast<double>(std::max<std::size_t>(stats_->brickCount(), 1)),
        changedBricks_,
        fromBlockRanges_ ? "block ranges (sparse topology, or merged over ranks)" : "voxel pass",
        voxelPassMs_, activeMs_);
    ctx.log(buf);
  }
  startLookahead(vol, mask, *info);
  last_ = info;
  brickInfo.setData(info);
}

void ESSInfoGenerator::startLookahead(const std::shared_ptr<const Volume>& vol,
                                      const std::vector<std::uint64_t>& mask,
                                      ess::BrickInfo& info) {
  const auto promised = vol->representations().get<NextFrame>();
  if (!promised) return;
  // The next frame's statistics (only its changed bricks re-read) and flags, in the
  // background; the next process() takes them when that frame and this transfer function
  // arrive.
  lookahead_.start([future = promised->volume, previous = vol, stats = stats_, mask,
                    size = brickSize.get(), bins = bins.get(),
                    madeBy = identifier()]() -> std::shared_ptr<ess::BrickInfo> {
    std::shared_ptr<Volume> next;
    try {
      next = future.get();
    } catch (...) {
      return nullptr;  // the source reports its own error when that frame is asked for
    }
    auto ahead = std::make_shared<ess::BrickInfo>();
    if (sameVoxelLayout(*previous, *next)) {
      ahead->stats = ess::updateBrickStatistics(*previous, *stats, *next, ahead->changedBricks);
      ahead->allChanged = false;
      ahead->changedSince = previous->identity();
    } else {
      ahead->stats = ess::computeBrickStatistics(*next, size, bins);
      ahead->allChanged = true;
    }
    ahead->volume = next->identity();
    ahead->visibleBins = mask;
    ahead->madeBy = madeBy;
    ess::activeBricks(*ahead->stats, mask, ahead->active);
    for (std::uint8_t a : ahead->active) ahead->activeCount += a;
    return ahead;
  });
  info.next = lookahead_.future();
}

}  // namespace voxflow

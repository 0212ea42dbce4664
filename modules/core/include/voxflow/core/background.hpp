#pragma once
// Work for the next frame of a sequence, started while this one renders (the streaming
// pipeline, thesis §5.4): a thread at the lowest priority that runs its TBB work serially, so it
// takes only the cores the renderer leaves idle (with a CPU GL driver the renderer needs all).
#include <functional>
#include <future>
#include <memory>

namespace voxflow {

void lowerThisThreadsPriority();

// Runs `work` on such a thread; the shared future lets several consumers wait for it.
template <class T>
std::shared_future<T> runInBackground(std::function<T()> work);

// A processor's work for the next frame, started while this frame renders and taken when the
// next frame arrives with the inputs it was made for (the ESS info generator's statistics, the
// light-field caster's brick schedule): one pattern, written once.
template <class Result>
class FrameLookahead {
 public:
  // Starts `work` in the background (replacing what was pending); it returns null on failure.
  void start(std::function<std::shared_ptr<Result>()> work) {
    future_ = runInBackground<std::shared_ptr<Result>>(std::move(work));
  }
  // What the pending work made, when `madeFor(result)` says it was made for the current inputs;
  // null otherwise. Nothing is pending afterwards.
  std::shared_ptr<Result> take(const std::function<bool(const Result&)>& madeFor) {
    if (!future_.valid()) return nullptr;
    std::shared_ptr<Result> r = future_.get();
    future_ = {};
    return r && madeFor(*r) ? r : nullptr;
  }
  // The pending work, for consumers that start their own lookahead on it (BrickInfo::next).
  const std::shared_future<std::shared_ptr<Result>>& future() const { return future_; }

 private:
  std::shared_future<std::shared_ptr<Result>> future_;
};

// What a sequence source promises with a frame it publishes: the frame after it, being read or
// generated in the background. Downstream processors may start their own work for that frame
// (ESS info, brick schedules) before it is published. Attached to the published volume as a
// representation.
class Volume;
struct NextFrame {
  int frame = 0;
  std::shared_future<std::shared_ptr<Volume>> volume;
};

}  // namespace voxflow

#include "voxflow/core/background_impl.hpp"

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

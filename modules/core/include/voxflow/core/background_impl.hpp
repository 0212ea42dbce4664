#pragma once
// Template part of background.hpp.
#include <tbb/task_arena.h>

namespace voxflow {

template <class T>
std::shared_future<T> runInBackground(std::function<T()> work) {
  return std::async(std::launch::async,
                    [w = std::move(work)] {
                      lowerThisThreadsPriority();
                      tbb::task_arena serial(1);
                      return serial.execute(w);
                    })
      .share();
}

}  // namespace voxflow

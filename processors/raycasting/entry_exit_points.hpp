#pragma once
#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/gl/entry_exit.hpp"
#include "voxflow/gl/objects.hpp"

namespace voxflow {

// Entry and exit points of the volume's bounding box for one camera view.
class EntryExitPoints : public Processor {
 public:
  EntryExitPoints();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<Volume> volume{"volume", "Volume whose bounding box is intersected."};
  DataInport<Image> geometryDepth{
      "geometryDepth",
      "Optional: an image of imageSize whose depth is the window depth [0,1] of opaque geometry "
      "seen by this camera (a host application's depth buffer). Exit points stop at it.",
      true};
  DataOutport<Image> entry{"entry",
                           "RGBA32F: texture-space entry position (xyz) and ray distance t (w); "
                           "w = -1 where the ray misses."};
  DataOutport<Image> exit{"exit",
                          "RGBA32F: texture-space exit position (xyz) and ray distance t (w)."};

  CameraProperty camera;
  IntVec2Property imageSize;

 private:
  std::shared_ptr<gl::Texture> depthTexture_;  // geometryDepth on the GPU
  std::uint64_t depthContext_ = 0;             // the context's identity
  gl::EntryExitCache cache_;  // a new frame with the same box republishes the last images
};

}  // namespace voxflow

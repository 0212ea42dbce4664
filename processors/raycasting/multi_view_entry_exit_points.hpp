#pragma once
#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/gl/entry_exit.hpp"

namespace voxflow {

// Entry and exit points for every view of a light-field camera in one dispatch, as a quilt.
class MultiViewEntryExitPoints : public Processor {
 public:
  MultiViewEntryExitPoints();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<Volume> volume{"volume", "Volume whose bounding box is intersected."};
  DataOutport<Image> entry{"entry",
                           "RGBA32F quilt: per view's tile, texture-space entry position (xyz) "
                           "and ray distance t from that view's eye (w); w = -1 on a miss."};
  DataOutport<Image> exit{"exit", "RGBA32F quilt: texture-space exit position and ray distance."};

  LightFieldCameraProperty lightFieldCamera;
  IntVec2Property tileSize;
  OptionProperty device;
  FloatProperty quiltScale;

  // The light-field camera and tile size the settings give (a device preset replaces the
  // camera's views, cone and field of view, and the tile size).
  LightFieldCamera effectiveCamera() const;
  glm::ivec2 effectiveTileSize() const;

 private:
  gl::EntryExitCache cache_;  // a new frame with the same box republishes the last images
};

}  // namespace voxflow

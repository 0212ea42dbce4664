#pragma once
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/render_description.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/ess/brick_info.hpp"

namespace voxflow {
namespace gl {
class Texture;
class BrickPool;
}  // namespace gl

// The brute-force ray caster of DESIGN §5: marches every ray from entry to exit.
class VolumeRaycaster : public Processor, public ReferenceComparable {
 public:
  VolumeRaycaster();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;
  RenderDescription renderDescription() const override;

  DataInport<Volume> volume{"volume", "The volume to render."};
  DataInport<Image> entry{"entry", "Entry points (from EntryExitPoints)."};
  DataInport<Image> exit{"exit", "Exit points (from EntryExitPoints)."};
  DataInport<ess::BrickInfo> brickInfo{
      "brickInfo",
      "Optional, with volumeSampling: pool: only its active bricks are uploaded (the others are "
      "transparent, which the transfer function makes them anyway).",
      true};
  DataOutport<Image> image{"image", "Premultiplied linear RGBA rendering (RGBA32F or RGBA8)."};

  TransferFunctionProperty transferFunction;
  FloatProperty samplingRate;
  FloatProperty ertThreshold;
  BoolProperty shading;
  FloatProperty ambient;
  FloatProperty diffuse;
  FloatProperty specular;
  FloatProperty shininess;
  ColorProperty background;
  CameraProperty camera;
  IntProperty transferFunctionResolution;
  OptionProperty outputFormat;
  OptionProperty volumeSampling;
  IntProperty poolBrickSize;

 private:
  std::shared_ptr<gl::Texture> lut_;
  std::shared_ptr<gl::BrickPool> pool_;
  const void* poolKey_[3] = {nullptr, nullptr, nullptr};  // volume, brick info, context
  int poolBrickSizeUsed_ = 0;
};

}  // namespace voxflow

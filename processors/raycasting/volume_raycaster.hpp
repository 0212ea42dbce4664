#pragma once
#include <memory>

#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/core/render_description.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow {
namespace gl {
class Texture;
}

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

 private:
  std::shared_ptr<gl::Texture> lut_;
};

}  // namespace voxflow

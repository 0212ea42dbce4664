#pragma once
#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"
#include "voxflow/lookingglass/calibration.hpp"

namespace voxflow {

// Turns a quilt into the native image of a Looking Glass panel (docs/lookingglass.md): every
// sub-pixel shows the view its lenticule points it to, on the GPU.
class LookingGlassSwizzler : public Processor {
 public:
  LookingGlassSwizzler();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<Image> quilt{"quilt",
                          "A quilt whose image says its tiles (MultiViewEntryExitPoints' ray "
                          "casters and QuiltSource do): view 0 bottom left, rows bottom to top."};
  DataOutport<Image> panel{"panel", "The panel's native image (screenW x screenH)."};

  OptionProperty device;
  FilePathProperty calibrationFile;
  enum class ViewBlend { Nearest, Blend };
  enum class Override { Calibration, On, Off };
  EnumProperty<ViewBlend> views;
  EnumProperty<Override> invView;
  EnumProperty<Override> flipImageX;
  EnumProperty<Override> flipImageY;
  EnumProperty<Override> flipSubp;
  FloatProperty quiltAspect;
  enum class Sampling { Linear, Nearest };
  enum class Format { RGBA8, RGBA32F };
  EnumProperty<Sampling> sampling;
  EnumProperty<Format> outputFormat;

  // The calibration the settings give (the device preset or the file, with the overrides).
  lookingglass::Calibration calibration();
  double lastSwizzleMs() const { return lastMs_; }

 private:
  double lastMs_ = 0.0;
  lookingglass::Calibration fileCalibration_;
  std::string fileRead_;
};

}  // namespace voxflow

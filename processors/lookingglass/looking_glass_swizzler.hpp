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
  OptionProperty views;
  OptionProperty invView;
  OptionProperty flipImageX;
  OptionProperty flipImageY;
  OptionProperty flipSubp;
  FloatProperty quiltAspect;
  OptionProperty sampling;
  OptionProperty outputFormat;

  // The calibration the settings give (the device preset or the file, with the overrides).
  lookingglass::Calibration calibration();
  double lastSwizzleMs() const { return lastMs_; }

 private:
  double lastMs_ = 0.0;
  lookingglass::Calibration fileCalibration_;
  std::string fileRead_;
};

}  // namespace voxflow

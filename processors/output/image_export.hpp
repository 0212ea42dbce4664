#pragma once
#include <filesystem>

#include "voxflow/core/image.hpp"
#include "voxflow/core/processor.hpp"

namespace voxflow {

// Writes an image file (PNG 8-bit, EXR or TIFF float) atomically. A sink.
class ImageExport : public Processor {
 public:
  ImageExport();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataInport<Image> image{"image", "The image to write."};
  FilePathProperty file;
  BoolProperty overwrite;
  BoolProperty quiltName;

  // The file the last process() wrote (the quilt suffix included).
  const std::filesystem::path& writtenFile() const { return written_; }

 private:
  std::filesystem::path written_;
};

}  // namespace voxflow

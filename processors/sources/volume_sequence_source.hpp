#pragma once
#include <filesystem>
#include <vector>

#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow {

// One frame of a time-varying volume: read from a numbered file pattern or a folder, or
// generated. `voxflow run --frames A:B` steps its `frame` property and numbers the outputs.
class VolumeSequenceSource : public Processor {
 public:
  VolumeSequenceSource();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataOutport<Volume> volume{"volume", "The current frame."};

  OptionProperty mode;
  FilePathProperty files;
  OptionProperty generator;
  IntProperty frameCount;
  IntVec3Property dimensions;
  OptionProperty format;
  IntProperty seed;
  IntProperty frame;

  // Frames in the sequence (files found, or frameCount); lists the files when needed.
  int frames();

 private:
  std::vector<std::filesystem::path> paths_;
  std::string pathsFor_;  // the `files` value paths_ were listed for
};

}  // namespace voxflow

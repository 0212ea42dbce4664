#pragma once
#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow {

// Reads a volume file (.dat + .raw, .nrrd, .nhdr) or generates a deterministic synthetic volume.
class VolumeSource : public Processor {
 public:
  VolumeSource();
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataOutport<Volume> volume{"volume", "The loaded or generated volume."};

  enum class Mode { Generator, File };
  EnumProperty<Mode> mode;
  FilePathProperty file;
  OptionProperty generator;
  IntVec3Property dimensions;
  OptionProperty format;
  IntProperty seed;
  BoolProperty overrideValueRange;
  FloatVec2Property valueRange;
  enum class NonFinite { Error, Transparent };
  EnumProperty<NonFinite> nonFinite;
};

}  // namespace voxflow

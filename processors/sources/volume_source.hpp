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

  // auto (the default): the file when 'file' is set, else the generator. An explicit
  // generator with a file set is an error, never a silently generated picture.
  // memory: a volume given in code (provide(); Python: ws["source"].volume = array), which a
  // workspace file cannot hold.
  enum class Mode { Auto, Generator, File, Memory };
  EnumProperty<Mode> mode;
  // Makes this source output `v` (mode: memory) until another is given or the mode changes.
  // The voxels are shared, not copied; the source applies nonFinite and valueRange as it does
  // to a file's volume. Null forgets the volume.
  void provide(std::shared_ptr<const Volume> v);
  const std::shared_ptr<const Volume>& provided() const { return provided_; }
  Mode effectiveMode() const;
  void checkStatically() const override;
  FilePathProperty file;
  OptionProperty generator;
  IntVec3Property dimensions;
  OptionProperty format;
  IntProperty seed;
  BoolProperty overrideValueRange;
  FloatVec2Property valueRange;
  enum class NonFinite { Error, Transparent };
  EnumProperty<NonFinite> nonFinite;
  StringProperty component;
  StringProperty series;

 private:
  std::shared_ptr<const Volume> provided_;
};

}  // namespace voxflow

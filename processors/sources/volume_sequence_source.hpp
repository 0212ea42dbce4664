#pragma once
#include <filesystem>
#include <functional>
#include <future>
#include <string>
#include <vector>

#include "voxflow/core/processor.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::distributed {
class DistributedRender;
}

namespace voxflow {

// One frame of a time-varying volume: read from a numbered file pattern or a folder, or
// generated. `voxflow run --frames A:B` steps its `frame` property and numbers the outputs.
class VolumeSequenceSource : public Processor {
 public:
  VolumeSequenceSource();
  ~VolumeSequenceSource() override;
  static const ProcessorInfo& processorInfo();
  const ProcessorInfo& info() const override { return processorInfo(); }
  void process(EvaluationContext& ctx) override;

  DataOutport<Volume> volume{"volume", "The current frame."};

  // auto (the default): the files when 'files' is set, else the generator; an explicit
  // generator with 'files' set is an error.
  enum class Mode { Auto, Generator, Files };
  EnumProperty<Mode> mode;
  Mode effectiveMode() const;
  void checkStatically() const override;
  FilePathProperty files;
  enum class MissingFrames { Error, Skip };
  EnumProperty<MissingFrames> missingFrames;
  OptionProperty generator;
  IntProperty frameCount;
  IntVec3Property dimensions;
  OptionProperty format;
  IntProperty seed;
  IntProperty frame;
  BoolProperty prefetch;
  StringProperty component;

  // Frames in the sequence (files found, or frameCount); lists the files when needed.
  int frames();
  // Of the last process(): whether the frame came from the background thread, and how long
  // process() waited for it.
  bool lastFrameWasPrefetched() const { return prefetched_; }
  double lastPrefetchWaitMs() const { return lastWaitMs_; }

 private:
  std::vector<std::filesystem::path> paths_;
  std::string pathsFor_;  // the `files` value paths_ (or nifti_) were made for
  std::shared_ptr<const io::NiftiSequence> nifti_;  // files: one 4D NIfTI file
  // Reads frame `frame`, on demand where `inParts` (each rank its piece).
  std::function<std::shared_ptr<Volume>()> producer(int frame, int count, bool inParts) const;
  // A frame read on demand: the ranks find its ranges together; a frame that cannot be read in
  // parts is read whole and then again for the piece (io::readAndDiscard).
  std::shared_ptr<Volume> readInParts(std::shared_ptr<Volume> v, int frame,
                                      distributed::DistributedRender& ranks,
                                      EvaluationContext& ctx) const;
  mutable bool saidHowFramesAreRead_ = false;
  std::string settingsKey() const;  // every setting but `frame` and `prefetch`
  std::shared_future<std::shared_ptr<Volume>> next_;
  int nextFrame_ = -1;
  int lastFrame_ = -2;
  std::string lastKey_;
  std::string nextKey_;
  bool prefetched_ = false;
  double lastWaitMs_ = 0;
};

}  // namespace voxflow

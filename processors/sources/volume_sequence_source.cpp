#include "sources/volume_sequence_source.hpp"

#include <limits>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow {

const ProcessorInfo& VolumeSequenceSource::processorInfo() {
  static const ProcessorInfo info{
      "VolumeSequenceSource",
      "Volume Sequence Source",
      "sources",
      "One frame of a time-varying volume. In 'files' mode the frames are the files matching a "
      "pattern with one frame-number field ('frames/t_%03d.nrrd', sorted by number) or the "
      "volume files (.dat, .nrrd, .nhdr) of a folder, sorted by name; in 'generator' mode a "
      "deterministic expanding turbulent blob of frameCount frames whose front sweeps outwards, "
      "so only the bricks it passes change from frame to frame (an ESSInfoGenerator downstream "
      "re-reads only those and lists them). 'frame' picks the frame (0-based); "
      "`voxflow run --frames A:B` renders frames A to B and numbers the exported files.",
      false,
      false};
  return info;
}

VolumeSequenceSource::VolumeSequenceSource()
    : mode("mode", "Mode",
           {{"generator", "generate a time-varying synthetic volume"},
            {"files", "read the frames named by 'files'"}},
           "generator", "Where the frames come from."),
      files("files", "Files", FilePathProperty::Mode::Input, {},
            "A pattern with one frame-number field (%d or %0Nd) or a folder of volume files, "
            "relative to the workspace (mode: files)."),
      generator("generator", "Generator",
                {{"expandingBlob", "a turbulent blob growing from a quarter to most of the box"}},
                "expandingBlob", "Time-varying synthetic volume (mode: generator)."),
      frameCount("frameCount", "Frame count", 16, 1, 100000,
                 "Frames of the generated sequence (mode: generator)."),
      dimensions("dimensions", "Dimensions", glm::ivec3(128), glm::ivec3(1), glm::ivec3(8192),
                 "Voxels per axis of the generated frames (mode: generator)."),
      format("format", "Voxel format",
             {{"u8", "8-bit unsigned"},
              {"u16", "16-bit unsigned"},
              {"i16", "16-bit signed"},
              {"f32", "32-bit float"}},
             "u8", "Voxel format of the generated frames (mode: generator)."),
      seed("seed", "Seed", 1, 0, std::numeric_limits<int>::max(),
           "Seed of the generator's turbulence (mode: generator)."),
      frame("frame", "Frame", 0, 0, 100000, "The frame to publish, 0-based.") {
  addPort(volume);
  for (Property* p : std::initializer_list<Property*>{&mode, &files, &generator, &frameCount,
                                                      &dimensions, &format, &seed, &frame}) {
    addProperty(*p);
  }
}

int VolumeSequenceSource::frames() {
  if (mode.get() == "generator") return frameCount.get();
  if (files.get().empty())
    throw Error("mode is 'files' but 'files' is not set", files.errorContext());
  if (paths_.empty() || pathsFor_ != files.get()) {
    try {
      paths_ = io::sequenceFramePaths(files.path());
    } catch (const Error& e) {
      throw e.nestedIn(files.errorContext());
    }
    pathsFor_ = files.get();
  }
  return static_cast<int>(paths_.size());
}

void VolumeSequenceSource::process(EvaluationContext& ctx) {
  const int count = frames();
  const int f = frame.get();
  if (f >= count) {
    throw Error("frame " + std::to_string(f) + " is past the sequence's last frame (" +
                    std::to_string(count - 1) + ")",
                frame.errorContext());
  }
  std::shared_ptr<Volume> v;
  if (mode.get() == "files") {
    const auto& path = paths_[static_cast<std::size_t>(f)];
    if (ctx.log) ctx.log("frame " + std::to_string(f) + ": reading " + path.string());
    try {
      v = io::readVolume(path);
    } catch (const Error& e) {
      throw e.nestedIn(files.errorContext());
    }
  } else {
    try {
      v = io::generateSequenceFrame(io::sequenceGeneratorFromString(generator.get()),
                                    dimensions.get(), voxelFormatFromString(format.get()), f, count,
                                    static_cast<std::uint32_t>(seed.get()));
    } catch (const Error& e) {
      throw e.nestedIn(dimensions.errorContext());
    }
  }
  volume.setData(std::move(v));
}

}  // namespace voxflow

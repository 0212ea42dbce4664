#include "sources/volume_sequence_source.hpp"

#include <chrono>
#include <cstdio>
#include <limits>

#include "voxflow/core/background.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/distributed/ranges_over_ranks.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow {

const ProcessorInfo& VolumeSequenceSource::processorInfo() {
  static const ProcessorInfo info{
      "VolumeSequenceSource",
      "Volume Sequence Source",
      "sources",
      "One frame of a time-varying volume. In 'files' mode the frames are the files matching a "
      "pattern with one frame-number field ('frames/t_%03d.nrrd', sorted by number), the "
      "volume files of a folder sorted by name, or the frames of one 4D NIfTI file; in 'generator' "
      "mode a "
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
           {{Mode::Auto, "auto", "read 'files' when it is set, else generate"},
            {Mode::Generator, "generator",
             "generate a time-varying synthetic volume ('files' must be empty)"},
            {Mode::Files, "files", "read the frames named by 'files'"}},
           Mode::Auto, "Where the frames come from."),
      files("files", "Files", FilePathProperty::Mode::Input, {},
            "A pattern with one frame-number field (%d or %0Nd) or a folder of volume files, "
            "relative to the workspace (mode: files)."),
      missingFrames(
          "missingFrames", "Missing frames",
          {{MissingFrames::Error, "error", "a number missing from a frame pattern is an error"},
           {MissingFrames::Skip, "skip", "the files that exist are the frames, in number order"}},
          MissingFrames::Error,
          "What a gap in a numbered frame pattern means (mode: files): an error naming "
          "the missing frame, or skip it (later frames move up)."),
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
      frame("frame", "Frame", 0, 0, 100000, "The frame to publish, 0-based."),
      prefetch("prefetch", "Prefetch", true,
               "After publishing a frame, read or generate the next one on a background thread "
               "while the rest of the network renders this one (the streaming pipeline's first "
               "stage). Starts once frames are asked for in order (frame f right after f-1), so "
               "a single render never produces a frame it does not show. Not in a "
               "data-parallel run over ranks (voxflow-mpi), where each rank reads only its "
               "piece of each frame file (docs/distributed.md)."),
      component("component", "Component", "",
                "For frames with several values per voxel (vectors, RGB): the component index "
                "(0, 1, ...), magnitude, or colour (RGB or RGBA kept as colour, as VolumeSource "
                "does); empty for one-component frames (several are then an error naming the "
                "count).") {
  addPort(volume);
  for (Property* p : std::initializer_list<Property*>{&mode, &files, &missingFrames, &generator,
                                                      &frameCount, &dimensions, &format, &seed,
                                                      &frame, &prefetch, &component}) {
    addProperty(*p);
  }
}

VolumeSequenceSource::Mode VolumeSequenceSource::effectiveMode() const {
  if (mode.value() != Mode::Auto) return mode.value();
  return files.get().empty() ? Mode::Generator : Mode::Files;
}

void VolumeSequenceSource::checkStatically() const {
  withErrorContext(component.errorContext(), [&] { io::ComponentChoice::parse(component.get()); });
  if (mode.value() == Mode::Generator && !files.get().empty()) {
    throw Error("'files' is set (" + quoteExcerpt(files.get()) +
                    ") but mode is 'generator', which would ignore it: set mode: files (or auto) "
                    "to read them, or remove 'files'",
                mode.errorContext());
  }
}

int VolumeSequenceSource::frames() {
  checkStatically();
  if (effectiveMode() == Mode::Generator) return frameCount.get();
  if (files.get().empty())
    throw Error("mode is 'files' but 'files' is not set", files.errorContext());
  // One 4D NIfTI file: its frames (read and decompressed once).
  if (io::isNiftiFile(files.path()) && std::filesystem::is_regular_file(files.path())) {
    if (!nifti_ || pathsFor_ != files.get()) {
      try {
        nifti_ = std::make_shared<io::NiftiSequence>(files.path());
      } catch (const Error& e) {
        throw e.nestedIn(files.errorContext());
      }
      paths_.clear();
      pathsFor_ = files.get();
    }
    return nifti_->frames();
  }
  nifti_.reset();
  const std::string listedFor = files.get() + '|' + missingFrames.get();
  if (paths_.empty() || pathsFor_ != listedFor) {
    try {
      paths_ = io::sequenceFramePaths(files.path(), missingFrames.value() == MissingFrames::Skip);
    } catch (const Error& e) {
      throw e.nestedIn(files.errorContext());
    }
    pathsFor_ = listedFor;
  }
  return static_cast<int>(paths_.size());
}

VolumeSequenceSource::~VolumeSequenceSource() {
  if (next_.valid()) next_.wait();
}

std::function<std::shared_ptr<Volume>()> VolumeSequenceSource::producer(int f, int count,
                                                                        bool inParts) const {
  // Copies of the settings only: the function may run on another thread.
  const io::ComponentChoice choice = withErrorContext(
      component.errorContext(), [&] { return io::ComponentChoice::parse(component.get()); });
  if (effectiveMode() == Mode::Files && nifti_) {
    return [sequence = nifti_, f, choice, inParts, context = files.errorContext()] {
      try {
        return sequence->frame(f, choice, inParts);
      } catch (const Error& e) {
        throw e.nestedIn(context);
      }
    };
  }
  if (effectiveMode() == Mode::Files) {
    return [path = paths_[static_cast<std::size_t>(f)], choice, inParts,
            context = files.errorContext()] {
      try {
        io::ReadOptions options;
        options.component = choice;
        options.onDemand = inParts;
        return io::readVolume(path, options);
      } catch (const Error& e) {
        throw e.nestedIn(context);
      }
    };
  }
  return [gen = io::sequenceGeneratorFromString(generator.get()), dims = dimensions.get(),
          fmt = voxelFormatFromString(format.get()), f, count,
          s = static_cast<std::uint32_t>(seed.get()), context = dimensions.errorContext()] {
    try {
      return io::generateSequenceFrame(gen, dims, fmt, f, count, s);
    } catch (const Error& e) {
      throw e.nestedIn(context);
    }
  };
}

std::string VolumeSequenceSource::settingsKey() const {
  std::string key = mode.get() + '|' + files.get() + '|' + generator.get() + '|' +
                    std::to_string(frameCount.get()) + '|' + format.get() + '|' +
                    std::to_string(seed.get());
  const glm::ivec3 d = dimensions.get();
  for (int k = 0; k < 3; ++k) key += '|' + std::to_string(d[k]);
  return key;
}

std::shared_ptr<Volume> VolumeSequenceSource::readInParts(std::shared_ptr<Volume> v, int f,
                                                          distributed::DistributedRender& ranks,
                                                          EvaluationContext& ctx) const {
  const bool say = ctx.log && ranks.isRoot() && !saidHowFramesAreRead_;
  saidHowFramesAreRead_ = true;
  try {
    if (v->readsOnDemand()) {
      distributed::summariseOverRanks(*v, ranks);
      if (say) ctx.log("reading the frames in parts: each rank its piece of each frame");
      return v;
    }
    if (nifti_) {
      // A compressed 4D NIfTI file (or one of several components): decoded once, kept whole.
      if (say) {
        ctx.log(files.get() +
                " cannot be read in parts (compressed, or of several components): every rank "
                "holds it whole");
      }
      return v;
    }
    if (say) {
      ctx.log("frame " + std::to_string(f) + " (" + v->source().format +
              ") cannot be read in parts: every rank reads each frame whole and keeps its piece");
    }
    io::ReadOptions options;
    options.component = io::ComponentChoice::parse(component.get());
    return io::readAndDiscard(paths_[static_cast<std::size_t>(f)], options, std::move(v));
  } catch (const Error& e) {
    throw e.nestedIn(files.errorContext());
  }
}

void VolumeSequenceSource::process(EvaluationContext& ctx) {
  const int count = frames();
  const int f = frame.get();
  if (f >= count) {
    throw Error("frame " + std::to_string(f) + " is past the sequence's last frame (" +
                    std::to_string(count - 1) + ")",
                frame.errorContext());
  }
  const std::string key = settingsKey();
  // Over ranks (data parallel), each reads only its piece of each frame file, as VolumeSource
  // reads its file (docs/distributed.md), a 4D NIfTI file's frames included.
  auto* ranks = ctx.has<distributed::DistributedRender>()
                    ? &ctx.get<distributed::DistributedRender>()
                    : nullptr;
  const bool inParts = distributed::readsInParts(ranks) && effectiveMode() == Mode::Files;
  std::shared_ptr<Volume> v;
  if (next_.valid()) {
    const bool usable = nextFrame_ == f && nextKey_ == key;
    const auto t0 = std::chrono::steady_clock::now();
    std::shared_ptr<Volume> fetched = next_.get();  // rethrows the background thread's error
    next_ = {};
    lastWaitMs_ =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (usable) v = std::move(fetched);
  }
  prefetched_ = v != nullptr;
  if (prefetched_) {
    if (ctx.log) {
      char buf[120];
      std::snprintf(buf, sizeof buf, "frame %d: prefetched (waited %.1f ms)", f, lastWaitMs_);
      ctx.log(buf);
    }
  } else {
    lastWaitMs_ = 0;
    if (ctx.log && effectiveMode() == Mode::Files && !nifti_) {
      ctx.log("frame " + std::to_string(f) + ": reading " +
              paths_[static_cast<std::size_t>(f)].string());
    }
    v = producer(f, count, inParts)();
  }
  if (inParts) v = readInParts(std::move(v), f, *ranks, ctx);
  // Only once frames are being stepped in order: a single render must not pay for a frame it
  // never shows.
  const bool stepping = lastFrame_ == f - 1 && lastKey_ == key;
  lastFrame_ = f;
  lastKey_ = key;
  // (Not frames read in parts: reading one is opening its file, and its ranges are a collective
  // step of the ranks, on this thread.)
  if (prefetch.get() && stepping && f + 1 < count && !inParts) {
    nextFrame_ = f + 1;
    nextKey_ = key;
    // In the background, on cores the renderer leaves idle. Downstream processors learn of it
    // through the published frame and may start on frame f + 1 themselves.
    next_ = runInBackground<std::shared_ptr<Volume>>(producer(f + 1, count, false));
    auto promised = std::make_shared<NextFrame>();
    promised->frame = f + 1;
    promised->volume = next_;
    v->representations().set(promised);
  }
  volume.setData(std::move(v));
}

}  // namespace voxflow

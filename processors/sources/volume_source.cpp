#include "sources/volume_source.hpp"

#include <cmath>
#include <limits>

#include "voxflow/core/evaluator.hpp"
#include "voxflow/distributed/distributed_render.hpp"
#include "voxflow/distributed/ranges_over_ranks.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/volume_formats.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow {

const ProcessorInfo& VolumeSource::processorInfo() {
  // The formats come from the one format table (voxflow/io/volume_formats.hpp), so this text,
  // `describe` and the docs never list other formats than readVolume reads.
  static const ProcessorInfo info{
      "VolumeSource",
      "Volume Source",
      "sources",
      "Reads a volume file, or generates a deterministic synthetic volume of any size: a sphere "
      "shell, smooth noise turbulence, thin branching strands (like a micro-CT of a flower) or "
      "a dense supernova-like blob. Formats: " +
          io::volumeFormatsText() +
          ". Spacing and orientation from the file become the volume's model matrix, in "
          "voxflow's world frame (RAS for anatomical data); the data range is computed from the "
          "voxels. `voxflow info FILE` shows what a file holds.",
      false,
      false};
  return info;
}

namespace {
// The format table's extensions, and "/" for a folder.
std::vector<std::string> fileExtensions() {
  std::vector<std::string> e = io::volumeFileExtensions();
  e.push_back("/");
  return e;
}

std::vector<OptionProperty::Option> generatorOptions() {
  return {{"sphereShell", "a thin spherical shell (mostly empty space)"},
          {"noise", "smooth noise turbulence filling the box"},
          {"strands", "thin branching strands, ~96% empty (micro-CT of a flower)"},
          {"blob", "a dense turbulent supernova-like blob"}};
}
}  // namespace

VolumeSource::VolumeSource()
    : mode("mode", "Mode",
           {{Mode::Auto, "auto", "read 'file' when it is set, else generate"},
            {Mode::Generator, "generator", "generate a synthetic volume ('file' must be empty)"},
            {Mode::File, "file", "read the volume file 'file'"},
            {Mode::Memory, "memory",
             "the volume given in code (Python: ws[\"source\"].volume = array; C++: "
             "VolumeSource::provide); not in a workspace file"}},
           Mode::Auto, "Where the volume comes from."),
      file("file", "File", FilePathProperty::Mode::Input, fileExtensions(),
           "Volume file, relative to the workspace (mode: file); a folder (ending in '/') of TIFF "
           "slices or DICOM files. Formats: " +
               io::volumeFormatsText() + "."),
      generator("generator", "Generator", generatorOptions(), "sphereShell",
                "Synthetic volume to generate (mode: generator)."),
      dimensions("dimensions", "Dimensions", glm::ivec3(128), glm::ivec3(1), glm::ivec3(8192),
                 "Voxels per axis of the generated volume (mode: generator)."),
      format("format", "Voxel format",
             {{"u8", "8-bit unsigned"},
              {"u16", "16-bit unsigned"},
              {"i16", "16-bit signed"},
              {"f32", "32-bit float"}},
             "u8", "Voxel format of the generated volume (mode: generator)."),
      seed("seed", "Seed", 1, 0, std::numeric_limits<int>::max(),
           "Seed of the generator's pseudo-random structure (mode: generator)."),
      overrideValueRange("overrideValueRange", "Override value range", false,
                         "Use 'valueRange' instead of the range from the file or generator."),
      valueRange("valueRange", "Value range", glm::dvec2(0.0, 1.0),
                 glm::dvec2(-std::numeric_limits<double>::max()),
                 glm::dvec2(std::numeric_limits<double>::max()),
                 "Data values mapped to the transfer function's 0 and 1 (with "
                 "overrideValueRange)."),
      nonFinite("nonFinite", "Non-finite voxels",
                {{NonFinite::Error, "error", "stop with an error naming the count"},
                 {NonFinite::Transparent, "transparent", "render NaN/Inf voxels as empty space"}},
                NonFinite::Error, "What to do with NaN or infinite voxels (f32 data)."),
      component("component", "Component", "",
                "For files with several values per voxel (vectors, RGB, complex): the component "
                "index (0, 1, ...), magnitude, or colour (RGB or RGBA kept as each sample's "
                "colour, the alpha or the luminance giving opacity through the transfer "
                "function; dense volume sampling); empty for one-component files (several are "
                "then an error naming the count)."),
      series("series", "Series", "",
             "For a DICOM folder of several series: the SeriesInstanceUID, SeriesNumber or "
             "SeriesDescription of the one to read (`voxflow info FOLDER` lists them); empty when "
             "the folder holds one series.") {
  addPort(volume);
  for (Property* p : std::initializer_list<Property*>{
           &mode, &file, &generator, &dimensions, &format, &seed, &overrideValueRange, &valueRange,
           &nonFinite, &component, &series}) {
    addProperty(*p);
  }
}

void VolumeSource::provide(std::shared_ptr<const Volume> v) {
  provided_ = std::move(v);
  if (provided_ && mode.value() != Mode::Memory) {
    mode.setValue(Mode::Memory);  // invalidates the processor
  } else {
    invalidate(InvalidationLevel::Output);
  }
}

VolumeSource::Mode VolumeSource::effectiveMode() const {
  if (mode.value() != Mode::Auto) return mode.value();
  return file.get().empty() ? Mode::Generator : Mode::File;
}

void VolumeSource::checkStatically() const {
  withErrorContext(component.errorContext(), [&] { io::ComponentChoice::parse(component.get()); });
  if (mode.value() == Mode::Generator && !file.get().empty()) {
    throw Error("'file' is set (" + quoteExcerpt(file.get()) +
                    ") but mode is 'generator', which would ignore it: set mode: file (or auto) "
                    "to read it, or remove 'file'",
                mode.errorContext());
  }
}

void VolumeSource::process(EvaluationContext& ctx) {
  checkStatically();
  std::shared_ptr<Volume> v;
  if (effectiveMode() == Mode::Memory) {
    if (!provided_) {
      throw Error(
          "mode is 'memory' but no volume was given in code (Python: "
          "ws[\"" +
              identifier() + "\"].volume = array; C++: VolumeSource::provide)",
          mode.errorContext());
    }
    // A copy of the volume object shares the voxels; the ranges below change the copy only.
    v = std::make_shared<Volume>(*provided_);
    if (v->nonFiniteCount() == v->voxelCount()) {
      throw Error("all " + std::to_string(v->voxelCount()) +
                      " voxels of the given volume are NaN or infinite: nothing to render",
                  mode.errorContext());
    }
  } else if (effectiveMode() == Mode::File) {
    if (file.get().empty()) throw Error("mode is 'file' but no file is set", file.errorContext());
    try {
      if (ctx.log) ctx.log("reading " + file.get());
      io::ReadOptions options;
      options.component = io::ComponentChoice::parse(component.get());
      options.series = series.get();
      // Over ranks, each reads only what its piece needs (docs/distributed.md).
      auto* ranks = ctx.has<distributed::DistributedRender>()
                        ? &ctx.get<distributed::DistributedRender>()
                        : nullptr;
      options.onDemand = distributed::readsInParts(ranks);
      v = io::readVolume(file.path(), options);
      if (v->readsOnDemand()) {
        distributed::summariseOverRanks(*v, *ranks);
        if (ctx.log && ranks->isRoot()) {
          ctx.log("reading " + v->regionReader()->describe() + " in parts: each rank its piece");
        }
      } else if (options.onDemand) {
        // Read and discard: every rank reads it whole now and again for its piece, keeping
        // only the piece (docs/distributed.md).
        if (ctx.log && ranks->isRoot()) {
          ctx.log(file.get() + " cannot be read in parts (" + v->source().format +
                  " that is compressed, or of several components): every rank reads it whole" +
                  (v->hasColour() ? " and keeps it (a colour volume)" : " and keeps its piece"));
        }
        v = io::readAndDiscard(file.path(), options, std::move(v));
      }
    } catch (const Error& e) {
      throw e.nestedIn(file.errorContext());
    }
  } else {
    try {
      const glm::ivec3 d = dimensions.get();
      if (ctx.log && static_cast<double>(d.x) * d.y * d.z > 64.0 * 1024 * 1024) {
        ctx.log("generating " + generator.get() + " " + std::to_string(d.x) + " x " +
                std::to_string(d.y) + " x " + std::to_string(d.z));
      }
      v = io::generateVolume(io::volumeGeneratorFromString(generator.get()), dimensions.get(),
                             voxelFormatFromString(format.get()),
                             static_cast<std::uint32_t>(seed.get()));
    } catch (const Error& e) {
      throw e.nestedIn(dimensions.errorContext());
    }
  }
  if (v->nonFiniteCount() > 0) {
    if (nonFinite.value() == NonFinite::Error) {
      throw Error(std::to_string(v->nonFiniteCount()) +
                      " voxels are NaN or infinite; set nonFinite: transparent to render them "
                      "as empty space",
                  nonFinite.errorContext());
    }
    // Infinite voxels become NaN so the ray casters skip them like NaN (into a copy of the
    // voxels when they are borrowed, as a volume given in code is).
    // A volume read on demand turns them to NaN as it reads (io::plainVoxelRegions).
    if (v->format() == VoxelFormat::F32 && v->borrowsData() && !v->regionReader()) {
      const auto* src = v->data();
      Volume owned(v->dimensions(), v->format(), std::vector<std::byte>(src, src + v->byteSize()));
      owned.setSpacing(v->spacing());
      owned.setModelMatrix(v->modelMatrix());
      owned.setRanges(v->dataRange(), v->nonFiniteCount());
      owned.setValueRange(v->valueRange());
      if (v->hasColour()) {
        owned.setColour({v->colour(), v->colour() + 4 * v->voxelCount()});
      }
      *v = std::move(owned);
    }
    if (v->format() == VoxelFormat::F32 && !v->regionReader()) {
      auto* f = reinterpret_cast<float*>(v->mutableData());
      for (std::size_t i = 0; i < v->voxelCount(); ++i) {
        if (std::isinf(f[i])) f[i] = std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  if (overrideValueRange.get()) {
    const glm::dvec2 r = valueRange.get();
    if (!(r.y > r.x)) {
      throw Error("value range needs min < max", valueRange.errorContext());
    }
    v->setValueRange({r.x, r.y});
  }
  volume.setData(std::move(v));
}

}  // namespace voxflow

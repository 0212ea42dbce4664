#include "voxflow/io/volume_readers.hpp"
#include "voxflow/io/region_reading.hpp"

#include "voxflow/io/gzip.hpp"
#include "voxflow/io/volume_formats.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

#include "byte_source.hpp"
#include "header_fields.hpp"
#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/modules.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/io/world_frame.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;
using detail::dimsText;
using detail::fileAt;
using detail::lower;
using detail::makeVolume;
using detail::parseNumbers;
using detail::readVoxelBytes;
using detail::swapBytes;
using detail::trim;

namespace {
std::mutex& readerMutex() {
  static std::mutex m;
  return m;
}
std::vector<VolumeReader>& moduleReaders() {
  static std::vector<VolumeReader> readers;
  return readers;
}
const VolumeReader* findModuleReader(const fs::path& file) {
  std::lock_guard lock(readerMutex());
  for (const VolumeReader& r : moduleReaders()) {
    if (r.accepts(file)) return &r;
  }
  return nullptr;
}
// The optional module that reads `file`'s format (volume_formats.hpp), or empty.
std::string moduleFor(const fs::path& file) {
  if (const VolumeFormat* f = volumeFormatOf(file)) return f->module;
  if (isDicomFile(file) || isDicomSeriesFolder(file)) return "dicom";
  return {};
}
}  // namespace

void registerVolumeReader(VolumeReader reader) {
  std::lock_guard lock(readerMutex());
  moduleReaders().push_back(std::move(reader));
}

bool isDicomFile(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  if (ext == ".dcm" || ext == ".ima") return true;
  std::ifstream in(file, std::ios::binary);
  char magic[132] = {};
  return in.read(magic, sizeof magic) && std::string(magic + 128, 4) == "DICM";
}

bool isDicomSeriesFolder(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return false;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (!entry.is_regular_file()) continue;
    if (isDicomFile(entry.path())) return true;
  }
  return false;
}

namespace {
using Reader = std::shared_ptr<Volume> (*)(const fs::path&, const ReadOptions&);
std::shared_ptr<Volume> readInFileFrame(const fs::path& file, const ReadOptions& options) {
  const std::string ext = lower(file.extension().string());
  // The built-in readers, by the format table (volume_formats.hpp); the readers of one
  // component ignore the options (readVolume checks a choice against the components).
  static const std::map<std::string, Reader> builtIn = {
      {"Inviwo .dat + raw",
       [](const fs::path& f, const ReadOptions& o) { return readDatVolume(f, o); }},
      {"NRRD", readNrrdVolume},
      {"NIfTI-1/2",
       [](const fs::path& f, const ReadOptions& o) { return readNiftiVolume(f, 0, o); }},
      {"CCP4/MRC", [](const fs::path& f, const ReadOptions&) { return readCcp4Volume(f); }},
      {"TIFF stack", readTiffStack},
      {"NanoVDB", [](const fs::path& f, const ReadOptions& o) { return readNanoVdbVolume(f, o); }}};
  if (const VolumeFormat* f = volumeFormatOf(file); f && f->module.empty()) {
    const auto reader = builtIn.find(f->name);
    if (reader == builtIn.end()) throw Error("no reader for " + f->name, fileAt(file));
    return reader->second(file, options);
  }
  if (isTiffStack(file)) return readTiffStack(file, options);
  // A module's reader: its errors say which reader it was.
  auto viaModule = [&](const VolumeReader& r) {
    try {
      return r.read(file, options);
    } catch (const Error& e) {
      throw Error(e.message() + " (" + r.name + " reader)", e.context(), e.kind());
    }
  };
  if (const VolumeReader* r = findModuleReader(file)) return viaModule(*r);
  if (const std::string module = moduleFor(file); !module.empty()) {
    std::error_code ec;
    if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
    loadModule(module, "reading " + file.string());
    if (const VolumeReader* r = findModuleReader(file)) return viaModule(*r);
  }
  throw Error("unsupported volume file extension " + quoteExcerpt(ext) +
                  " (supported: " + volumeFormatsText() + ")",
              fileAt(file));
}
}  // namespace

ComponentChoice ComponentChoice::parse(const std::string& text) {
  ComponentChoice c;
  if (text.empty()) return c;
  if (text == "magnitude") {
    c.kind = Kind::Magnitude;
    return c;
  }
  if (text == "colour" || text == "color") {
    c.kind = Kind::Colour;
    return c;
  }
  std::size_t used = 0;
  int index = -1;
  try {
    index = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || index < 0) {
    throw Error(
        "'component' is empty (one-component files), a component index (0, 1, ...), "
        "magnitude or colour (RGB and RGBA data), got " +
        quoteExcerpt(text));
  }
  c.kind = Kind::Index;
  c.index = index;
  return c;
}

std::string ComponentChoice::describe(int components) const {
  if (kind == Kind::Colour) {
    return components == 4 ? "RGBA kept as colour, opacity from the alpha"
                           : "RGB kept as colour, opacity from the luminance";
  }
  return kind == Kind::Magnitude
             ? "the magnitude of " + std::to_string(components) + " components"
             : "component " + std::to_string(index) + " of " + std::to_string(components);
}

Error ComponentChoice::needsChoice(int components, const std::string& where) const {
  return Error(where + " holds " + std::to_string(components) +
               " components per voxel; voxflow renders one scalar: set the source's 'component' "
               "to an index (0 to " +
               std::to_string(components - 1) + "), magnitude" +
               (components == 3 || components == 4 ? ", or colour (RGB(A) kept as colour)" : ""));
}

void ComponentChoice::requireFits(int components, const ErrorContext& where) const {
  if (kind == Kind::Scalar) {
    if (components > 1) throw needsChoice(components, where.file.empty() ? "the data" : where.file);
    return;
  }
  if (kind == Kind::Colour) {
    if (components == 3 || components == 4) return;
    throw Error(
        "'component' is colour, which needs RGB or RGBA data (3 or 4 components per "
        "voxel), but it holds " +
            (components == 1 ? std::string("one") : std::to_string(components)),
        where);
  }
  const bool fits = kind == Kind::Magnitude ? components > 1 : index < components;
  if (fits) return;
  const std::string chosen = kind == Kind::Magnitude ? "magnitude" : std::to_string(index);
  throw Error("'component' is " + chosen + " but it holds " +
                  (components == 1 ? std::string("one component per voxel")
                                   : std::to_string(components) + " components per voxel (0 to " +
                                         std::to_string(components - 1) + ")"),
              where);
}

std::shared_ptr<Volume> readVolume(const fs::path& file, const ReadOptions& options) {
  std::shared_ptr<Volume> volume = readInFileFrame(file, options);
  SourceDescription& source = volume->mutableSource();
  // Readers of one component ignore the choice: one that does not fit is an error here.
  if (source.components == 1) options.component.requireFits(1, fileAt(file));
  if (source.format.empty()) {
    const VolumeFormat* f = volumeFormatOf(file);
    source.format = f ? f->name : isTiffStack(file) ? "TIFF stack" : "DICOM";
  }
  if (!options.series.empty() && source.format != "DICOM") {
    throw Error("'series' is " + quoteExcerpt(options.series) +
                    ", which chooses among the series of a DICOM folder, but this is " +
                    source.format,
                fileAt(file));
  }
  if (source.reader.empty()) source.reader = "voxflow";
  toVoxflowWorld(*volume);
  return volume;
}

// ---- Inviwo .dat ----------------------------------------------------------------------------

std::shared_ptr<Volume> readDatVolume(const fs::path& file, const ReadOptions& options) {
  std::ifstream in(file);
  if (!in) {
    throw Error(fs::exists(file) ? "cannot be read" : "volume file not found", fileAt(file));
  }
  std::map<std::string, std::pair<std::string, int>> fields;
  std::string line;
  int n = 0;
  std::size_t headerBytes = 0;
  while (detail::headerLine(in, line, headerBytes, file, n + 1)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto colon = t.find(':');
    if (colon == std::string::npos) {
      throw Error("expected 'Key: value', got " + quoteExcerpt(t), fileAt(file, n));
    }
    fields[lower(trim(t.substr(0, colon)))] = {trim(t.substr(colon + 1)), n};
  }
  auto need = [&](const char* key) -> std::pair<std::string, int> {
    auto it = fields.find(key);
    if (it == fields.end()) throw Error(std::string("missing '") + key + "'", fileAt(file));
    return it->second;
  };
  const auto [rawName, rawLine] = need("rawfile");
  const auto [resText, resLine] = need("resolution");
  const auto [fmtText, fmtLine] = need("format");

  const auto res = parseNumbers(resText, file, resLine, "Resolution");
  if (res.size() != 3) throw Error("'Resolution' needs three numbers", fileAt(file, resLine));
  glm::i64vec3 dims;
  for (int i = 0; i < 3; ++i) {
    if (res[static_cast<std::size_t>(i)] != std::floor(res[static_cast<std::size_t>(i)]) ||
        std::abs(res[static_cast<std::size_t>(i)]) > 9.0e18) {
      throw Error("'Resolution' must be integers", fileAt(file, resLine));
    }
    dims[i] = static_cast<std::int64_t>(res[static_cast<std::size_t>(i)]);
  }
  {
    ErrorContext c = fileAt(file, resLine);
    withErrorContext(c, [&] { checkedVoxelCount(dims, VoxelFormat::U8, "'Resolution'"); });
  }

  const std::string fmt = lower(fmtText);
  VoxelFormat format;
  if (fmt == "uchar" || fmt == "uint8") {
    format = VoxelFormat::U8;
  } else if (fmt == "ushort" || fmt == "uint16") {
    format = VoxelFormat::U16;
  } else if (fmt == "short" || fmt == "int16") {
    format = VoxelFormat::I16;
  } else if (fmt == "float" || fmt == "float32") {
    format = VoxelFormat::F32;
  } else {
    throw Error(
        "unsupported Format " + quoteExcerpt(fmtText) + " (supported: UCHAR, USHORT, SHORT, FLOAT)",
        fileAt(file, fmtLine));
  }

  const fs::path raw = file.parent_path() / rawName;
  const std::uint64_t expected =
      checkedVoxelCount(dims, format, file.string()) * bytesPerVoxel(format);
  const std::string says = dimsText(dims) + " voxels of " + toString(format) + " = " +
                           std::to_string(expected) + " bytes";
  bool bigEndian = false;
  if (auto it = fields.find("byteorder"); it != fields.end()) {
    const std::string order = lower(it->second.first);
    if (order == "bigendian") {
      bigEndian = true;
    } else if (order != "littleendian") {
      throw Error("'ByteOrder' must be LittleEndian or BigEndian", fileAt(file, it->second.second));
    }
  }
  std::shared_ptr<Volume> volume;
  if (options.onDemand) {
    if (const auto at = detail::locateVoxelBytes(raw, file, detail::ByteSource::Encoding::Plain, 0,
                                                 0, expected, says)) {
      const StoredType type = format == VoxelFormat::U8    ? StoredType::U8
                              : format == VoxelFormat::U16 ? StoredType::U16
                              : format == VoxelFormat::I16 ? StoredType::I16
                                                           : StoredType::F32;
      volume = Volume::readOnDemand(
          glm::ivec3(dims), format,
          plainVoxelRegions(raw, file, *at, glm::ivec3(dims), type, bigEndian, {}));
    }
  }
  if (!volume) {
    std::vector<std::byte> bytes =
        readVoxelBytes(raw, file, detail::ByteSource::Encoding::Plain, 0, 0, expected, says);
    if (bigEndian) swapBytes(bytes, bytesPerVoxel(format));
    volume = makeVolume(dims, format, std::move(bytes), raw, file);
  }

  std::string spacingKey = fields.count("spacing") ? "spacing" : "slicethickness";
  if (auto it = fields.find(spacingKey); it != fields.end()) {
    const auto s = parseNumbers(it->second.first, file, it->second.second, "Spacing");
    if (s.size() != 3)
      throw Error("'Spacing' needs three numbers", fileAt(file, it->second.second));
    withErrorContext(fileAt(file, it->second.second), [&] {
      volume->setSpacing({s[0], s[1], s[2]});
    });
  }
  SourceDescription& source = volume->mutableSource();
  for (const char* key : {"datarange", "valuerange"}) {
    if (auto it = fields.find(key); it != fields.end()) {
      const auto r = parseNumbers(it->second.first, file, it->second.second, key);
      if (r.size() != 2 || !(r[1] > r[0])) {
        throw Error(std::string("'") + key + "' needs two numbers, min < max",
                    fileAt(file, it->second.second));
      }
      (std::string(key) == "datarange" ? source.statedDataRange : source.statedValueRange) =
          ValueRange{r[0], r[1]};
    }
  }
  if (!volume->readsOnDemand()) {
    volume->computeRanges();
    applyStatedRanges(*volume);
  }
  return volume;
}

}  // namespace voxflow::io

namespace voxflow::io {

std::vector<std::filesystem::path> sequenceFramePaths(const std::filesystem::path& spec,
                                                      bool skipMissingFrames) {
  namespace fs = std::filesystem;
  // Every format of the table is a frame format (a folder of .vti frames, as a pattern of
  // them; .raw files are the data of .dat frames, not frames).
  auto isVolumeFile = [](const fs::path& p) {
    return volumeFormatOf(p) != nullptr && !isDataHalf(p);
  };
  std::vector<fs::path> frames;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& entry : fs::directory_iterator(spec)) {
      if (entry.is_regular_file() && isVolumeFile(entry.path())) frames.push_back(entry.path());
    }
    std::sort(frames.begin(), frames.end());
    if (frames.empty()) {
      throw Error("no volume files in the folder " + spec.string() +
                  " (volume files: " + volumeFormatsText() + ")");
    }
    return frames;
  }
  // A pattern: prefix, one %d or %0Nd field, suffix (in the file name only).
  const std::string name = spec.filename().string();
  const std::size_t pct = name.find('%');
  std::size_t end = pct;
  if (pct != std::string::npos) {
    end = pct + 1;
    while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end]))) ++end;
  }
  if (pct == std::string::npos || end >= name.size() || name[end] != 'd' ||
      name.find('%', end) != std::string::npos) {
    throw Error("'" + spec.string() +
                "' is neither a folder nor a file pattern with one frame-number field (%d or "
                "%03d)");
  }
  const std::string prefix = name.substr(0, pct), suffix = name.substr(end + 1);
  const fs::path folder = spec.has_parent_path() ? spec.parent_path() : fs::path(".");
  std::vector<std::pair<long long, fs::path>> numbered;
  if (fs::is_directory(folder, ec)) {
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string f = entry.path().filename().string();
      if (f.size() <= prefix.size() + suffix.size() || f.compare(0, prefix.size(), prefix) != 0 ||
          f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0) {
        continue;
      }
      const std::string digits = f.substr(prefix.size(), f.size() - prefix.size() - suffix.size());
      if (digits.empty() || digits.size() > 12 ||
          !std::all_of(digits.begin(), digits.end(),
                       [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
        continue;
      }
      numbered.emplace_back(std::stoll(digits), entry.path());
    }
  }
  std::sort(numbered.begin(), numbered.end());
  if (numbered.empty()) throw Error("no file matches the frame pattern " + spec.string());
  // Frame numbers must run without a gap or a repeat: a missing file would otherwise shift
  // every later frame (frame 5 showing t_006) without a word.
  for (std::size_t i = 1; i < numbered.size(); ++i) {
    const auto& [before, beforePath] = numbered[i - 1];
    const auto& [n, p] = numbered[i];
    if (n == before) {
      throw Error("frame number " + std::to_string(n) + " matches two files, '" +
                  beforePath.filename().string() + "' and '" + p.filename().string() + "'");
    }
    if (n != before + 1 && !skipMissingFrames) {
      throw Error("frame " + std::to_string(before + 1) +
                  (n > before + 2 ? " to " + std::to_string(n - 1) : std::string()) +
                  " of the pattern " + spec.filename().string() + " is missing (between '" +
                  beforePath.filename().string() + "' and '" + p.filename().string() +
                  "'); set missingFrames: skip to render the frames that exist");
    }
  }
  for (auto& [n, p] : numbered) frames.push_back(p);
  return frames;
}

}  // namespace voxflow::io

#include "voxflow/io/volume_readers.hpp"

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
#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/modules.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/workspace.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;
using detail::fileAt;
using detail::lower;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

void swapBytes(std::vector<std::byte>& data, std::size_t width) {
  if (width < 2) return;
  for (std::size_t i = 0; i + width <= data.size(); i += width) {
    std::reverse(data.begin() + static_cast<std::ptrdiff_t>(i),
                 data.begin() + static_cast<std::ptrdiff_t>(i + width));
  }
}

std::vector<double> parseNumbers(const std::string& s, const fs::path& file, int line,
                                 const std::string& field);

// The one whole number a field holds (e.g. 'dimension: 3'), within [lo, hi].
std::int64_t oneInteger(const std::string& s, const fs::path& file, int line,
                        const std::string& field, double lo, double hi) {
  const std::vector<double> v = parseNumbers(s, file, line, field);
  if (v.size() != 1 || !(v[0] >= lo && v[0] <= hi) || v[0] != std::floor(v[0])) {
    throw Error("'" + field + "' must be one whole number from " + std::to_string(std::int64_t(lo)) +
                    " to " + std::to_string(std::int64_t(hi)) + ", got " + quoteExcerpt(s),
                fileAt(file, line));
  }
  return static_cast<std::int64_t>(v[0]);
}

std::string dimsText(const glm::i64vec3& d) {
  return std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z);
}

// Exactly `expected` voxel bytes of `dataFile` after `offset` file bytes and `byteSkip` data
// bytes (-1: the data ends the file, plain data only), read without trusting the header: the
// size is checked against the file's length and the memory budget before anything is read,
// and gzip data is inflated only as far as the header says.
std::vector<std::byte> readVoxelBytes(const fs::path& dataFile, const fs::path& header,
                                      detail::ByteSource::Encoding encoding, std::uint64_t offset,
                                      std::int64_t byteSkip, std::uint64_t expected,
                                      const std::string& says) {
  detail::ByteSource source(dataFile, header, encoding, offset);
  const std::string name = "'" + dataFile.filename().string() + "'";
  auto mismatch = [&](std::uint64_t holds) {
    return Error(name + " holds " + std::to_string(holds) + " bytes but the header says " + says,
                 fileAt(header));
  };
  std::uint64_t skip = 0;
  if (byteSkip == -1) {
    if (!source.knownSize()) {
      throw Error("'byte skip: -1' needs plain data in a regular file", fileAt(header));
    }
    if (*source.knownSize() < expected) throw mismatch(*source.knownSize());
    skip = *source.knownSize() - expected;
  } else if (byteSkip < 0) {
    throw Error("'byte skip' must be -1 or at least 0", fileAt(header));
  } else {
    skip = static_cast<std::uint64_t>(byteSkip);
  }
  const std::uint64_t need = checkedSum(skip, expected, header.string());
  if (source.knownSize() && *source.knownSize() != need) {
    throw mismatch(*source.knownSize() - std::min(skip, *source.knownSize()));
  }
  requireMemory(expected, name + " (" + says + ")");
  if (source.skip(skip) < skip) throw mismatch(0);
  std::vector<std::byte> bytes;
  source.read(bytes, expected);
  if (bytes.size() < expected) {
    if (source.compressed()) {
      throw Error("gzip data holds " + std::to_string(bytes.size()) +
                      " bytes but the header says " + std::to_string(expected),
                  fileAt(dataFile));
    }
    throw mismatch(bytes.size());
  }
  source.expectEnd(expected);
  return bytes;
}

std::shared_ptr<Volume> makeVolume(const glm::i64vec3& dims, VoxelFormat format,
                                   std::vector<std::byte> bytes, const fs::path& dataFile,
                                   const fs::path& header) {
  const std::size_t expected =
      checkedVoxelCount(dims, format, header.string()) * bytesPerVoxel(format);
  if (bytes.size() != expected) {
    throw Error("'" + dataFile.filename().string() + "' holds " + std::to_string(bytes.size()) +
                    " bytes but the header says " + dimsText(dims) + " voxels of " +
                    toString(format) + " = " + std::to_string(expected) + " bytes",
                fileAt(header));
  }
  return std::make_shared<Volume>(glm::ivec3(dims), format, std::move(bytes));
}

std::vector<double> parseNumbers(const std::string& s, const fs::path& file, int line,
                                 const std::string& field) {
  std::vector<double> out;
  std::string token;
  std::istringstream in(s);
  while (in >> token) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      throw Error("'" + field + "': " + quoteExcerpt(token) + " is not a number", fileAt(file, line));
    }
  }
  return out;
}

}  // namespace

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
  if (isDicomSeriesFolder(file)) return "vtk";
  return {};
}
}  // namespace

void registerVolumeReader(VolumeReader reader) {
  std::lock_guard lock(readerMutex());
  moduleReaders().push_back(std::move(reader));
}

bool isDicomFile(const fs::path& file) {
  if (lower(file.extension().string()) == ".dcm") return true;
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

std::shared_ptr<Volume> readVolume(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  // The built-in readers, by the format table (volume_formats.hpp).
  static const std::map<std::string, std::shared_ptr<Volume> (*)(const fs::path&)> builtIn = {
      {"Inviwo .dat + raw", readDatVolume},
      {"NRRD", readNrrdVolume},
      {"NIfTI-1/2", [](const fs::path& f) { return readNiftiVolume(f); }},
      {"CCP4/MRC", readCcp4Volume},
      {"TIFF stack", readTiffStack},
      {"VTK XML image data", readVtiVolume},
      {"NanoVDB", readNanoVdbVolume}};
  if (const VolumeFormat* f = volumeFormatOf(file); f && f->module.empty()) {
    const auto reader = builtIn.find(f->name);
    if (reader == builtIn.end()) throw Error("no reader for " + f->name, fileAt(file));
    return reader->second(file);
  }
  if (isTiffStack(file)) return readTiffStack(file);
  // A module's reader: its errors say which reader it was.
  auto viaModule = [&](const VolumeReader& r) {
    try {
      return r.read(file);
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

// ---- Inviwo .dat ----------------------------------------------------------------------------

std::shared_ptr<Volume> readDatVolume(const fs::path& file) {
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
    throw Error("unsupported Format " + quoteExcerpt(fmtText) + " (supported: UCHAR, USHORT, SHORT, FLOAT)",
                fileAt(file, fmtLine));
  }

  const fs::path raw = file.parent_path() / rawName;
  const std::uint64_t expected =
      checkedVoxelCount(dims, format, file.string()) * bytesPerVoxel(format);
  std::vector<std::byte> bytes =
      readVoxelBytes(raw, file, detail::ByteSource::Encoding::Plain, 0, 0, expected,
                     dimsText(dims) + " voxels of " + toString(format) + " = " +
                         std::to_string(expected) + " bytes");
  if (auto it = fields.find("byteorder"); it != fields.end()) {
    const std::string order = lower(it->second.first);
    if (order == "bigendian") {
      swapBytes(bytes, bytesPerVoxel(format));
    } else if (order != "littleendian") {
      throw Error("'ByteOrder' must be LittleEndian or BigEndian", fileAt(file, it->second.second));
    }
  }
  auto volume = makeVolume(dims, format, std::move(bytes), raw, file);

  std::string spacingKey = fields.count("spacing") ? "spacing" : "slicethickness";
  if (auto it = fields.find(spacingKey); it != fields.end()) {
    const auto s = parseNumbers(it->second.first, file, it->second.second, "Spacing");
    if (s.size() != 3)
      throw Error("'Spacing' needs three numbers", fileAt(file, it->second.second));
    withErrorContext(fileAt(file, it->second.second), [&] {
      volume->setSpacing({s[0], s[1], s[2]});
    });
  }
  volume->computeRanges();
  for (const char* key : {"datarange", "valuerange"}) {
    if (auto it = fields.find(key); it != fields.end()) {
      const auto r = parseNumbers(it->second.first, file, it->second.second, key);
      if (r.size() != 2 || !(r[1] > r[0])) {
        throw Error(std::string("'") + key + "' needs two numbers, min < max",
                    fileAt(file, it->second.second));
      }
      if (std::string(key) == "datarange") {
        volume->setDataRange({r[0], r[1]});
        volume->setValueRange({r[0], r[1]});
      } else {
        volume->setValueRange({r[0], r[1]});
      }
    }
  }
  return volume;
}

// ---- NRRD -----------------------------------------------------------------------------------

std::shared_ptr<Volume> readNrrdVolume(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw Error(fs::exists(file) ? "cannot be read" : "volume file not found", fileAt(file));
  }
  std::string line;
  std::size_t headerBytes = 0;
  if (!detail::headerLine(in, line, headerBytes, file, 1, 64) || line.rfind("NRRD000", 0) != 0) {
    throw Error("not a NRRD file (no 'NRRD000x' magic line)", fileAt(file, 1));
  }
  std::map<std::string, std::pair<std::string, int>> fields;
  int n = 1;
  bool sawBlank = false;
  while (detail::headerLine(in, line, headerBytes, file, n + 1)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      sawBlank = true;
      break;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
    const auto colon = line.find(": ");
    if (colon == std::string::npos) {
      throw Error("expected 'field: value', got " + quoteExcerpt(line), fileAt(file, n));
    }
    fields[lower(trim(line.substr(0, colon)))] = {trim(line.substr(colon + 2)), n};
  }
  const std::size_t dataStart = headerBytes;
  auto need = [&](const char* key) -> std::pair<std::string, int> {
    auto it = fields.find(key);
    if (it == fields.end())
      throw Error(std::string("missing NRRD field '") + key + "'", fileAt(file));
    return it->second;
  };

  const auto [typeText, typeLine] = need("type");
  const std::string type = lower(typeText);
  VoxelFormat format;
  if (type == "uchar" || type == "unsigned char" || type == "uint8" || type == "uint8_t") {
    format = VoxelFormat::U8;
  } else if (type == "ushort" || type == "unsigned short" || type == "unsigned short int" ||
             type == "uint16" || type == "uint16_t") {
    format = VoxelFormat::U16;
  } else if (type == "short" || type == "short int" || type == "signed short" ||
             type == "signed short int" || type == "int16" || type == "int16_t") {
    format = VoxelFormat::I16;
  } else if (type == "float") {
    format = VoxelFormat::F32;
  } else {
    throw Error("unsupported NRRD type " + quoteExcerpt(typeText) + " (supported: uchar, ushort, short, float)",
                fileAt(file, typeLine));
  }

  const auto [dimText, dimLine] = need("dimension");
  const auto [sizesText, sizesLine] = need("sizes");
  const auto sizes = parseNumbers(sizesText, file, sizesLine, "sizes");
  const int dimension = static_cast<int>(oneInteger(dimText, file, dimLine, "dimension", 1, 16));
  if (static_cast<int>(sizes.size()) != dimension) {
    throw Error("'sizes' has " + std::to_string(sizes.size()) + " entries but 'dimension' is " +
                    std::to_string(dimension),
                fileAt(file, sizesLine));
  }
  // A leading axis of size 1 (a one-component "vector" axis) is allowed.
  std::vector<double> spatial = sizes;
  if (dimension == 4 && sizes[0] == 1.0) spatial.erase(spatial.begin());
  if (spatial.size() != 3) {
    throw Error("only 3D scalar volumes are supported, this file has dimension " +
                    std::to_string(dimension),
                fileAt(file, dimLine));
  }
  glm::i64vec3 dims;
  for (int i = 0; i < 3; ++i) {
    const double s = spatial[static_cast<std::size_t>(i)];
    if (s != std::floor(s) || std::abs(s) > 9.0e18) {
      throw Error("'sizes' must be integers", fileAt(file, sizesLine));
    }
    dims[i] = static_cast<std::int64_t>(s);
  }
  withErrorContext(fileAt(file, sizesLine), [&] { checkedVoxelCount(dims, format, "'sizes'"); });
  const std::size_t expected =
      checkedVoxelCount(dims, format, file.string()) * bytesPerVoxel(format);

  std::string encoding = "raw";
  if (auto it = fields.find("encoding"); it != fields.end()) encoding = lower(it->second.first);
  if (encoding == "gz") encoding = "gzip";
  if (encoding != "raw" && encoding != "gzip") {
    throw Error("unsupported NRRD encoding " + quoteExcerpt(encoding) + " (supported: raw, gzip)",
                fileAt(file, fields["encoding"].second));
  }

  // The data: attached after the blank line, or in a detached file.
  fs::path dataFile = file;
  std::uint64_t offset = 0;
  std::string dataKey = fields.count("data file") ? "data file" : "datafile";
  if (auto it = fields.find(dataKey); it != fields.end()) {
    const std::string name = it->second.first;
    if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos) {
      throw Error("multi-file NRRD data (" + quoteExcerpt(name) + ") is not supported",
                  fileAt(file, it->second.second));
    }
    dataFile = fs::path(name).is_absolute() ? fs::path(name) : file.parent_path() / name;
  } else {
    if (!sawBlank) throw Error("the header does not end with a blank line", fileAt(file, n));
    offset = static_cast<std::uint64_t>(dataStart);
  }
  std::int64_t byteSkip = 0;
  if (auto it = fields.find("byte skip"); it != fields.end()) {
    byteSkip = oneInteger(it->second.first, file, it->second.second, "byte skip", -1, 9.0e18);
  }
  if (encoding == "gzip" && byteSkip < 0) {
    throw Error("'byte skip: -1' is not allowed with gzip", fileAt(file));
  }
  std::vector<std::byte> bytes = readVoxelBytes(
      dataFile, file,
      encoding == "raw" ? detail::ByteSource::Encoding::Plain : detail::ByteSource::Encoding::Gzip,
      offset, byteSkip, expected,
      dimsText(dims) + " voxels of " + toString(format) + " = " + std::to_string(expected) +
          " bytes");

  if (bytesPerVoxel(format) > 1) {
    std::string endian = "little";
    if (auto it = fields.find("endian"); it != fields.end()) endian = lower(it->second.first);
    if (endian == "big") {
      swapBytes(bytes, bytesPerVoxel(format));
    } else if (endian != "little") {
      throw Error("'endian' must be little or big", fileAt(file, fields["endian"].second));
    }
  }
  auto volume = makeVolume(dims, format, std::move(bytes), dataFile, file);

  // Geometry: space directions (+ space origin), else spacings.
  if (auto it = fields.find("space directions"); it != fields.end()) {
    std::string s = it->second.first;
    std::vector<glm::dvec3> dirs;
    std::size_t pos = 0;
    while ((pos = s.find('(', pos)) != std::string::npos) {
      const auto end = s.find(')', pos);
      if (end == std::string::npos) break;
      std::string inner = s.substr(pos + 1, end - pos - 1);
      std::replace(inner.begin(), inner.end(), ',', ' ');
      const auto v = parseNumbers(inner, file, it->second.second, "space directions");
      if (v.size() != 3) {
        throw Error("'space directions' vectors need three components",
                    fileAt(file, it->second.second));
      }
      dirs.emplace_back(v[0], v[1], v[2]);
      pos = end + 1;
    }
    if (dirs.size() != 3) {
      throw Error("'space directions' needs three vectors", fileAt(file, it->second.second));
    }
    glm::dvec3 spacing;
    glm::dmat4 model(1.0);
    for (int i = 0; i < 3; ++i) {
      spacing[i] = glm::length(dirs[static_cast<std::size_t>(i)]);
      if (!(spacing[i] > 0.0)) {
        throw Error("'space directions' has a zero vector", fileAt(file, it->second.second));
      }
      model[i] = glm::dvec4(dirs[static_cast<std::size_t>(i)] / spacing[i], 0.0);
    }
    withErrorContext(fileAt(file, it->second.second), [&] { volume->setSpacing(spacing); });
    glm::dvec3 origin(0.0);
    bool hasOrigin = false;
    if (auto o = fields.find("space origin"); o != fields.end()) {
      std::string inner = o->second.first;
      std::replace(inner.begin(), inner.end(), ',', ' ');
      std::replace(inner.begin(), inner.end(), '(', ' ');
      std::replace(inner.begin(), inner.end(), ')', ' ');
      const auto v = parseNumbers(inner, file, o->second.second, "space origin");
      if (v.size() != 3)
        throw Error("'space origin' needs three numbers", fileAt(file, o->second.second));
      origin = {v[0], v[1], v[2]};
      hasOrigin = true;
    }
    // NRRD's origin is the centre of the first voxel; voxflow's model matrix places the corner.
    glm::dvec3 corner = origin - 0.5 * (dirs[0] + dirs[1] + dirs[2]);
    if (!hasOrigin)
      corner =
          -0.5 * (dirs[0] * double(dims.x) + dirs[1] * double(dims.y) + dirs[2] * double(dims.z));
    model[3] = glm::dvec4(corner, 1.0);
    volume->setModelMatrix(model);
  } else if (auto sp = fields.find("spacings"); sp != fields.end()) {
    auto s = parseNumbers(sp->second.first, file, sp->second.second, "spacings");
    if (dimension == 4 && s.size() == 4) s.erase(s.begin());
    if (s.size() != 3)
      throw Error("'spacings' needs three numbers", fileAt(file, sp->second.second));
    withErrorContext(fileAt(file, sp->second.second), [&] {
      volume->setSpacing({s[0], s[1], s[2]});
    });
  }
  volume->computeRanges();
  return volume;
}

void writeNrrdVolume(const Volume& volume, const fs::path& file, bool gzip) {
  const glm::ivec3 d = volume.dimensions();
  const glm::dmat4 m = volume.modelMatrix();
  const glm::dvec3 s = volume.spacing();
  std::ostringstream h;
  h.precision(17);
  const char* type = "uchar";
  switch (volume.format()) {
    case VoxelFormat::U8:
      type = "uchar";
      break;
    case VoxelFormat::U16:
      type = "ushort";
      break;
    case VoxelFormat::I16:
      type = "short";
      break;
    case VoxelFormat::F32:
      type = "float";
      break;
  }
  h << "NRRD0004\n# written by voxflow\ntype: " << type << "\ndimension: 3\nsizes: " << d.x << " "
    << d.y << " " << d.z << "\nspace: 3D-right-handed\nspace directions:";
  glm::dvec3 dirs[3];
  for (int i = 0; i < 3; ++i) {
    dirs[i] = glm::dvec3(m[i]) * s[i];
    h << " (" << dirs[i].x << "," << dirs[i].y << "," << dirs[i].z << ")";
  }
  const glm::dvec3 origin = glm::dvec3(m[3]) + 0.5 * (dirs[0] + dirs[1] + dirs[2]);
  h << "\nspace origin: (" << origin.x << "," << origin.y << "," << origin.z << ")\n";
  h << "endian: little\nencoding: " << (gzip ? "gzip" : "raw") << "\n\n";
  std::string out = h.str();
  if (gzip) {
    out += gzipBytes(volume.data(), volume.byteSize());
  } else {
    out.append(reinterpret_cast<const char*>(volume.data()), volume.byteSize());
  }
  writeFileAtomically(file, out);
}

}  // namespace voxflow::io

namespace voxflow::io {

std::vector<std::filesystem::path> sequenceFramePaths(const std::filesystem::path& spec,
                                                      bool skipMissingFrames) {
  namespace fs = std::filesystem;
  // Every format of the table is a frame format (a folder of .vti frames, as a pattern of
  // them; .raw files are the data of .dat frames, not frames).
  auto isVolumeFile = [](const fs::path& p) { return volumeFormatOf(p) != nullptr; };
  std::vector<fs::path> frames;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& entry : fs::directory_iterator(spec)) {
      if (entry.is_regular_file() && isVolumeFile(entry.path())) frames.push_back(entry.path());
    }
    std::sort(frames.begin(), frames.end());
    if (frames.empty()) {
      throw Error("no volume files in the folder " + spec.string() + " (volume files: " +
                  volumeFormatsText() + ")");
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

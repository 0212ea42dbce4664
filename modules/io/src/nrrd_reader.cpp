// NRRD (.nrrd with attached data, .nhdr with a detached data file), read in four steps: the
// header's fields, the layout they describe (type, sizes, which axes are spatial), the voxel
// bytes, and the geometry (space directions and origin in the frame `space:` names).
// The format: https://teem.sourceforge.net/nrrd/format.html (docs/dependencies.md says why this
// reader is our own).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "header_fields.hpp"
#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/io/gzip.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/stored_voxels.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/io/world_frame.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;
using detail::fileAt;
using detail::lower;

namespace {

struct NrrdField {
  std::string value;
  int line = 0;
};

struct NrrdHeader {
  fs::path file;
  std::map<std::string, NrrdField> fields;  // keys in lower case
  std::uint64_t dataStart = 0;              // byte after the blank line ending the header
  bool endsWithBlankLine = false;
  int lines = 0;

  const NrrdField* find(const std::string& key) const {
    const auto it = fields.find(key);
    return it == fields.end() ? nullptr : &it->second;
  }
  const NrrdField& need(const std::string& key) const {
    if (const NrrdField* f = find(key)) return *f;
    throw Error("missing NRRD field '" + key + "'", fileAt(file));
  }
};

NrrdHeader parseNrrdHeader(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw Error(fs::exists(file) ? "cannot be read" : "volume file not found", fileAt(file));
  }
  NrrdHeader h;
  h.file = file;
  std::string line;
  std::size_t headerBytes = 0;
  if (!detail::headerLine(in, line, headerBytes, file, 1, 64) || line.rfind("NRRD000", 0) != 0) {
    throw Error("not a NRRD file (no 'NRRD000x' magic line)", fileAt(file, 1));
  }
  h.lines = 1;
  while (detail::headerLine(in, line, headerBytes, file, h.lines + 1)) {
    ++h.lines;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      h.endsWithBlankLine = true;
      break;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
    const auto colon = line.find(": ");
    if (colon == std::string::npos) {
      throw Error("expected 'field: value', got " + quoteExcerpt(line), fileAt(file, h.lines));
    }
    h.fields[lower(detail::trim(line.substr(0, colon)))] = {detail::trim(line.substr(colon + 2)),
                                                            h.lines};
  }
  h.dataStart = headerBytes;
  return h;
}

StoredType nrrdType(const NrrdHeader& h) {
  static const std::map<std::string, StoredType> types = {
      {"signed char", StoredType::I8},
      {"int8", StoredType::I8},
      {"int8_t", StoredType::I8},
      {"uchar", StoredType::U8},
      {"unsigned char", StoredType::U8},
      {"uint8", StoredType::U8},
      {"uint8_t", StoredType::U8},
      {"short", StoredType::I16},
      {"short int", StoredType::I16},
      {"signed short", StoredType::I16},
      {"signed short int", StoredType::I16},
      {"int16", StoredType::I16},
      {"int16_t", StoredType::I16},
      {"ushort", StoredType::U16},
      {"unsigned short", StoredType::U16},
      {"unsigned short int", StoredType::U16},
      {"uint16", StoredType::U16},
      {"uint16_t", StoredType::U16},
      {"int", StoredType::I32},
      {"signed int", StoredType::I32},
      {"int32", StoredType::I32},
      {"int32_t", StoredType::I32},
      {"uint", StoredType::U32},
      {"unsigned int", StoredType::U32},
      {"uint32", StoredType::U32},
      {"uint32_t", StoredType::U32},
      {"longlong", StoredType::I64},
      {"long long", StoredType::I64},
      {"long long int", StoredType::I64},
      {"signed long long", StoredType::I64},
      {"signed long long int", StoredType::I64},
      {"int64", StoredType::I64},
      {"int64_t", StoredType::I64},
      {"ulonglong", StoredType::U64},
      {"unsigned long long", StoredType::U64},
      {"unsigned long long int", StoredType::U64},
      {"uint64", StoredType::U64},
      {"uint64_t", StoredType::U64},
      {"float", StoredType::F32},
      {"double", StoredType::F64}};
  const NrrdField& f = h.need("type");
  const auto it = types.find(lower(f.value));
  if (it == types.end()) {
    throw Error("unsupported NRRD type " + quoteExcerpt(f.value) +
                    " (supported: the integer types of 8 to 64 bits, float, double; not block)",
                fileAt(h.file, f.line));
  }
  return it->second;
}

// The space directions: one entry per axis, absent for a non-spatial axis ("none").
std::vector<std::optional<glm::dvec3>> spaceDirections(const NrrdHeader& h, int dimension,
                                                       int spaceDimension) {
  std::vector<std::optional<glm::dvec3>> dirs;
  const NrrdField* f = h.find("space directions");
  if (!f) return dirs;
  std::istringstream in(f->value);
  for (std::string token; in >> token;) {
    if (lower(token) == "none") {
      dirs.emplace_back();
      continue;
    }
    // A vector "(a,b,c)" has no spaces inside in the spec, but writers put some: read to ')'.
    while (token.find(')') == std::string::npos && in) {
      std::string more;
      if (!(in >> more)) break;
      token += more;
    }
    if (token.front() != '(' || token.back() != ')') {
      throw Error(
          "'space directions' entries are '(x,y,z)' vectors or 'none', got " + quoteExcerpt(token),
          fileAt(h.file, f->line));
    }
    std::string inner = token.substr(1, token.size() - 2);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    const auto v = detail::parseNumbers(inner, h.file, f->line, "space directions");
    if (static_cast<int>(v.size()) != spaceDimension) {
      throw Error("'space directions' vectors need " + std::to_string(spaceDimension) +
                      " components (the space's dimension)",
                  fileAt(h.file, f->line));
    }
    dirs.emplace_back(glm::dvec3(v[0], v[1], spaceDimension == 3 ? v[2] : 0.0));
  }
  if (static_cast<int>(dirs.size()) != dimension) {
    throw Error("'space directions' has " + std::to_string(dirs.size()) + " entries but " +
                    "'dimension' is " + std::to_string(dimension),
                fileAt(h.file, f->line));
  }
  return dirs;
}

struct NrrdLayout {
  StoredType type = StoredType::U8;
  int dimension = 3;
  std::vector<std::int64_t> sizes;
  std::vector<int> spatialAxes;       // indices into sizes, 2 or 3 of them
  int components = 1;                 // values per voxel: the size of a non-spatial axis
  bool componentsInterleaved = true;  // that axis is the first (else the last)
  glm::i64vec3 dims{1};               // voxflow's x, y, z (z = 1 for 2D)
  AnatomicalFrame frame = AnatomicalFrame::None;
  int spaceDimension = 3;
  std::vector<std::optional<glm::dvec3>> directions;  // per axis, when given
};

NrrdLayout nrrdLayout(const NrrdHeader& h) {
  NrrdLayout l;
  l.type = nrrdType(h);
  const NrrdField& dimField = h.need("dimension");
  const NrrdField& sizesField = h.need("sizes");
  l.dimension = static_cast<int>(
      detail::oneInteger(dimField.value, h.file, dimField.line, "dimension", 1, 16));
  for (const double s : detail::parseNumbers(sizesField.value, h.file, sizesField.line, "sizes")) {
    if (s != std::floor(s) || !(s >= 1.0) || s > 9.0e18) {
      throw Error("'sizes' must be positive integers", fileAt(h.file, sizesField.line));
    }
    l.sizes.push_back(static_cast<std::int64_t>(s));
  }
  if (static_cast<int>(l.sizes.size()) != l.dimension) {
    throw Error("'sizes' has " + std::to_string(l.sizes.size()) + " entries but 'dimension' is " +
                    std::to_string(l.dimension),
                fileAt(h.file, sizesField.line));
  }
  if (const NrrdField* space = h.find("space")) {
    l.frame =
        withErrorContext(fileAt(h.file, space->line), [&] { return nrrdSpaceFrame(space->value); });
    const std::string v = lower(space->value);
    l.spaceDimension = v.find("time") != std::string::npos ? 4 : 3;
    if (l.spaceDimension == 4) {
      throw Error("NRRD spaces with time (" + quoteExcerpt(space->value) +
                      ") are not read; give one frame per file",
                  fileAt(h.file, space->line));
    }
  } else if (const NrrdField* sd = h.find("space dimension")) {
    l.spaceDimension =
        static_cast<int>(detail::oneInteger(sd->value, h.file, sd->line, "space dimension", 2, 3));
  }
  l.directions = spaceDirections(h, l.dimension, l.spaceDimension);
  // The spatial axes: those with a space direction; without directions, all axes but a leading
  // one of a 4D file (a per-voxel "vector" axis).
  for (int i = 0; i < l.dimension; ++i) {
    const bool spatial = l.directions.empty()
                             ? !(l.dimension == 4 && i == 0)
                             : l.directions[static_cast<std::size_t>(i)].has_value();
    const std::int64_t size = l.sizes[static_cast<std::size_t>(i)];
    if (spatial) {
      l.spatialAxes.push_back(i);
    } else if (size != 1) {
      // One axis of components, first (interleaved) or last (planar); the source's
      // 'component' picks one or their magnitude.
      if (l.components != 1 || (i != 0 && i != l.dimension - 1) || size > 65536) {
        throw Error("axis " + std::to_string(i) + " holds " + std::to_string(size) +
                        " values per voxel; voxflow reads one axis of components, the first or "
                        "the last",
                    fileAt(h.file, sizesField.line));
      }
      l.components = static_cast<int>(size);
      l.componentsInterleaved = i == 0;
    }
  }
  if (l.spatialAxes.size() < 2 || l.spatialAxes.size() > 3 ||
      l.spatialAxes.back() - l.spatialAxes.front() + 1 != static_cast<int>(l.spatialAxes.size())) {
    throw Error("voxflow reads 2D and 3D images; this file has " +
                    std::to_string(l.spatialAxes.size()) + " spatial axes of " +
                    std::to_string(l.dimension),
                fileAt(h.file, dimField.line));
  }
  for (std::size_t i = 0; i < l.spatialAxes.size(); ++i) {
    l.dims[static_cast<int>(i)] = l.sizes[static_cast<std::size_t>(l.spatialAxes[i])];
  }
  withErrorContext(fileAt(h.file, sizesField.line),
                   [&] { checkedVoxelCount(l.dims, VoxelFormat::F32, "'sizes'"); });
  return l;
}

// Where a NRRD's voxel bytes are and how many the header says.
struct NrrdData {
  fs::path file;
  detail::ByteSource::Encoding encoding;
  std::uint64_t offset = 0;
  std::int64_t byteSkip = 0;
  std::uint64_t expected = 0;
  std::string says;
};

NrrdData nrrdData(const NrrdHeader& h, const NrrdLayout& l) {
  std::string encoding = "raw";
  if (const NrrdField* e = h.find("encoding")) encoding = lower(e->value);
  if (encoding == "gz") encoding = "gzip";
  if (encoding != "raw" && encoding != "gzip") {
    throw Error("unsupported NRRD encoding " + quoteExcerpt(encoding) + " (supported: raw, gzip)",
                fileAt(h.file, h.find("encoding")->line));
  }
  // The data: attached after the blank line, or in a detached file.
  fs::path dataFile = h.file;
  std::uint64_t offset = 0;
  const NrrdField* detached = h.find("data file") ? h.find("data file") : h.find("datafile");
  if (detached) {
    const std::string& name = detached->value;
    if (name.rfind("LIST", 0) == 0 || name.find('%') != std::string::npos) {
      throw Error("multi-file NRRD data (" + quoteExcerpt(name) + ") is not supported",
                  fileAt(h.file, detached->line));
    }
    dataFile = fs::path(name).is_absolute() ? fs::path(name) : h.file.parent_path() / name;
  } else {
    if (!h.endsWithBlankLine) {
      throw Error("the header does not end with a blank line", fileAt(h.file, h.lines));
    }
    offset = h.dataStart;
  }
  std::int64_t byteSkip = 0;
  if (const NrrdField* skip = h.find("byte skip")) {
    byteSkip = detail::oneInteger(skip->value, h.file, skip->line, "byte skip", -1, 9.0e18);
  }
  if (encoding == "gzip" && byteSkip < 0) {
    throw Error("'byte skip: -1' is not allowed with gzip", fileAt(h.file));
  }
  const std::uint64_t count = checkedVoxelCount(l.dims, VoxelFormat::F32, h.file.string());
  const std::uint64_t expected =
      checkedProduct({static_cast<std::int64_t>(count), static_cast<std::int64_t>(l.components),
                      static_cast<std::int64_t>(storedBytes(l.type))},
                     h.file.string());
  return {
      dataFile,
      encoding == "raw" ? detail::ByteSource::Encoding::Plain : detail::ByteSource::Encoding::Gzip,
      offset,
      byteSkip,
      expected,
      detail::dimsText(l.dims) + " voxels of " + toString(l.type) + " = " +
          std::to_string(expected) + " bytes"};
}

std::vector<std::byte> readNrrdData(const NrrdHeader& h, const NrrdLayout& l) {
  const NrrdData d = nrrdData(h, l);
  return detail::readVoxelBytes(d.file, h.file, d.encoding, d.offset, d.byteSkip, d.expected,
                                d.says);
}

bool nrrdBigEndian(const NrrdHeader& h, const NrrdLayout& l) {
  const NrrdField* e = h.find("endian");
  if (!e || storedBytes(l.type) == 1) return false;
  const std::string v = lower(e->value);
  if (v != "little" && v != "big") {
    throw Error("'endian' must be little or big", fileAt(h.file, e->line));
  }
  return v == "big";
}

// Spacing and model matrix from space directions (+ space origin), else from spacings. A 2D
// image becomes one slice whose normal completes its axes and whose thickness is the smaller
// pixel size (as for a single TIFF page).
void placeNrrdVolume(const NrrdHeader& h, const NrrdLayout& l, Volume& volume) {
  const int n = static_cast<int>(l.spatialAxes.size());
  std::vector<glm::dvec3> axes;
  if (!l.directions.empty()) {
    for (const int a : l.spatialAxes) axes.push_back(*l.directions[static_cast<std::size_t>(a)]);
  } else {
    std::vector<double> s(static_cast<std::size_t>(n), 1.0);
    if (const NrrdField* sp = h.find("spacings")) {
      std::istringstream in(sp->value);
      std::vector<double> all;
      for (std::string token; in >> token;) {
        all.push_back(lower(token) == "nan"
                          ? 1.0
                          : detail::parseNumbers(token, h.file, sp->line, "spacings")[0]);
      }
      if (static_cast<int>(all.size()) != l.dimension) {
        throw Error("'spacings' needs " + std::to_string(l.dimension) + " numbers",
                    fileAt(h.file, sp->line));
      }
      for (int i = 0; i < n; ++i) {
        s[static_cast<std::size_t>(i)] =
            all[static_cast<std::size_t>(l.spatialAxes[static_cast<std::size_t>(i)])];
      }
    }
    glm::dvec3 checked(1.0);
    for (int i = 0; i < n; ++i) checked[i] = s[static_cast<std::size_t>(i)];
    withErrorContext(fileAt(h.file, h.find("spacings") ? h.find("spacings")->line : 0),
                     [&] { volume.setSpacing(checked); });  // positive and finite
    for (int i = 0; i < n; ++i) {
      glm::dvec3 d(0.0);
      d[i] = s[static_cast<std::size_t>(i)];
      axes.push_back(d);
    }
  }
  const int line = h.find("space directions") ? h.find("space directions")->line
                   : h.find("spacings")       ? h.find("spacings")->line
                                              : 0;
  glm::dvec3 spacing(1.0);
  glm::dmat4 model(1.0);
  for (int i = 0; i < n; ++i) {
    spacing[i] = glm::length(axes[static_cast<std::size_t>(i)]);
    if (!(spacing[i] > 0.0) || !std::isfinite(spacing[i])) {
      throw Error("axis " + std::to_string(i) + " has a zero or invalid spacing",
                  fileAt(h.file, line));
    }
    model[i] = glm::dvec4(axes[static_cast<std::size_t>(i)] / spacing[i], 0.0);
  }
  if (n == 2) {
    const glm::dvec3 normal = glm::cross(glm::dvec3(model[0]), glm::dvec3(model[1]));
    if (!(glm::length(normal) > 1e-9)) {
      throw Error("the two image axes are parallel", fileAt(h.file, line));
    }
    model[2] = glm::dvec4(glm::normalize(normal), 0.0);
    spacing.z = std::min(spacing.x, spacing.y);
    axes.push_back(glm::dvec3(model[2]) * spacing.z);
  }
  withErrorContext(fileAt(h.file, line), [&] { volume.setSpacing(spacing); });
  if (l.directions.empty()) return;  // no space: the default placement, centred
  glm::dvec3 origin(0.0);
  const NrrdField* o = h.find("space origin");
  if (o) {
    std::string inner = o->value;
    for (char& c : inner) {
      if (c == ',' || c == '(' || c == ')') c = ' ';
    }
    const auto v = detail::parseNumbers(inner, h.file, o->line, "space origin");
    if (static_cast<int>(v.size()) != l.spaceDimension) {
      throw Error("'space origin' needs " + std::to_string(l.spaceDimension) + " numbers",
                  fileAt(h.file, o->line));
    }
    origin = {v[0], v[1], l.spaceDimension == 3 ? v[2] : 0.0};
  }
  // NRRD's origin is the centre of the first voxel; voxflow's model matrix places the corner.
  glm::dvec3 corner = origin - 0.5 * (axes[0] + axes[1] + axes[2]);
  if (!o) {
    corner = -0.5 *
             (axes[0] * double(l.dims.x) + axes[1] * double(l.dims.y) + axes[2] * double(l.dims.z));
  }
  model[3] = glm::dvec4(corner, 1.0);
  volume.setModelMatrix(model);
}

}  // namespace

std::shared_ptr<Volume> readNrrdVolume(const fs::path& file, const ReadOptions& options) {
  const NrrdHeader header = parseNrrdHeader(file);
  const NrrdLayout layout = nrrdLayout(header);
  if (layout.components > 1 && options.component.kind == ComponentChoice::Kind::Scalar) {
    throw options.component.needsChoice(layout.components, file.string());
  }
  std::shared_ptr<Volume> volume;
  if (options.onDemand && layout.components == 1) {
    const NrrdData d = nrrdData(header, layout);
    if (const auto at = detail::locateVoxelBytes(d.file, header.file, d.encoding, d.offset,
                                                 d.byteSkip, d.expected, d.says)) {
      const StoredType t = layout.type;
      const bool swap = nrrdBigEndian(header, layout);
      const Scaling none;
      const VoxelFormat format = convertedFormat(t, none);
      volume = Volume::readOnDemand(
          glm::ivec3(layout.dims), format,
          plainVoxelRegions(d.file, file, *at, glm::ivec3(layout.dims), t, swap, none));
    }
  }
  if (!volume) {
    std::vector<std::byte> bytes = readNrrdData(header, layout);
    const std::size_t count = checkedVoxelCount(layout.dims, VoxelFormat::F32, file.string());
    const std::size_t n = static_cast<std::size_t>(layout.components);
    ConvertedVoxels voxels = convertComponent(
        bytes.data(), count, layout.components, layout.componentsInterleaved ? n : 1,
        layout.componentsInterleaved ? 1 : count, layout.type, nrrdBigEndian(header, layout), {},
        options.component, file);
    std::vector<std::byte>().swap(bytes);
    volume = makeVolume(glm::ivec3(layout.dims), std::move(voxels));
  }
  placeNrrdVolume(header, layout, *volume);
  SourceDescription& d = volume->mutableSource();
  d.format = "NRRD";
  d.reader = "voxflow";
  d.storedType = toString(layout.type);
  d.frame = layout.frame;
  d.components = layout.components;
  if (layout.components > 1) d.notes.push_back(options.component.describe(layout.components));
  if (layout.spatialAxes.size() == 2) d.notes.push_back("a 2D image, read as one slice");
  if (!volume->readsOnDemand()) volume->computeRanges();
  return volume;
}

namespace {
// The NRRD space of a volume's model matrix: RAS once in voxflow's world, the reader's frame
// before, a plain right-handed space for data without anatomy.
const char* nrrdSpaceName(const SourceDescription& source) {
  if (source.frame == AnatomicalFrame::None) return "3D-right-handed";
  if (source.convertedToVoxflowWorld || source.frame == AnatomicalFrame::RAS) {
    return "right-anterior-superior";
  }
  return source.frame == AnatomicalFrame::LPS ? "left-posterior-superior"
                                              : "left-anterior-superior";
}
}  // namespace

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
    << d.y << " " << d.z << "\nspace: " << nrrdSpaceName(volume.source()) << "\nspace directions:";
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

#include "voxflow/vtk/readers.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <vtkCommand.h>
#include <vtkDICOMImageReader.h>
#include <vtkExecutive.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkMetaImageReader.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkStructuredPoints.h>
#include <vtkStructuredPointsReader.h>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/vtk/image_data.hpp"
#include "vtk_messages.hpp"

namespace voxflow::vtk {
namespace fs = std::filesystem;

namespace {

ErrorContext fileAt(const fs::path& file) {
  return fileContext(file.string());
}

using detail::MessageCollector;

template <class Reader>
vtkImageData* runReader(Reader* reader, const fs::path& file, const std::string& format) {
  vtkNew<MessageCollector> messages;
  reader->AddObserver(vtkCommand::ErrorEvent, messages);
  reader->AddObserver(vtkCommand::WarningEvent, messages);
  reader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, messages);
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!messages->errors.empty()) {
    throw Error("VTK's " + format + " reader failed: " + messages->errors, fileAt(file));
  }
  if (!image || image->GetNumberOfPoints() == 0 || !image->GetPointData()->GetScalars()) {
    throw Error("VTK's " + format + " reader found no image data" +
                    (messages->warnings.empty() ? "" : " (" + messages->warnings + ")"),
                fileAt(file));
  }
  return image;
}

void requireFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
}

std::shared_ptr<Volume> convert(vtkImageData* image, const fs::path& file) {
  try {
    // The volume borrows the reader's scalars; its reference keeps them after the reader is gone.
    return volumeFromImageData(image);
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// VTK's MetaIO reader prints a message and returns a partly filled image when the data is
// short, so the header's size is checked first: the data (local, or one detached file) must hold
// DimSize x ElementType x channels bytes (CompressedDataSize when compressed).
// The MetaImage header's "Key = value" lines up to ElementDataFile; `headerEnd` is the offset
// of the data after it (-1 when there is no ElementDataFile line).
std::map<std::string, std::string> metaImageHeader(const fs::path& file,
                                                   std::streamoff& headerEnd) {
  std::ifstream in(file, std::ios::binary);
  std::map<std::string, std::string> header;
  std::string line;
  headerEnd = -1;
  std::size_t headerBytes = 0;
  while (withErrorContext(fileContext(file.string()),
                          [&] { return getlineBounded(in, line, headerBytes); })) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) break;
    const std::string key = trim(line.substr(0, eq));
    header[key] = trim(line.substr(eq + 1));
    if (key == "ElementDataFile") {
      headerEnd = in.tellg();
      break;
    }
  }
  return header;
}

std::vector<double> numbersOf(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

void checkMetaImageSize(const fs::path& file, std::map<std::string, std::string> header,
                        std::streamoff headerEnd) {
  if (headerEnd < 0) return;  // VTK's reader reports what is missing
  static const std::map<std::string, std::uintmax_t> sizes = {
      {"MET_CHAR", 1},  {"MET_UCHAR", 1},  {"MET_SHORT", 2},     {"MET_USHORT", 2},
      {"MET_INT", 4},   {"MET_UINT", 4},   {"MET_LONG", 4},      {"MET_ULONG", 4},
      {"MET_FLOAT", 4}, {"MET_DOUBLE", 8}, {"MET_LONG_LONG", 8}, {"MET_ULONG_LONG", 8}};
  auto count = [&](const std::string& key) -> std::int64_t {
    const std::string& text = header[key];
    std::size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || v < 0) {
      throw Error("'" + key + "' must be a count, got " + quoteExcerpt(text), fileAt(file));
    }
    return v;
  };
  // The voxels' size, checked and within the memory budget before VTK allocates it.
  std::uint64_t voxelBytes = 0;
  if (const auto type = sizes.find(header["ElementType"]); type != sizes.end()) {
    voxelBytes = type->second;
    std::istringstream dims(header["DimSize"]);
    for (std::string d; dims >> d;) {
      header["DimSize "] = d;
      voxelBytes = checkedProduct({static_cast<std::int64_t>(voxelBytes), count("DimSize ")},
                                  file.string() + ": DimSize");
    }
    if (header.count("ElementNumberOfChannels")) {
      voxelBytes =
          checkedProduct({static_cast<std::int64_t>(voxelBytes), count("ElementNumberOfChannels")},
                         file.string() + ": ElementNumberOfChannels");
    }
    requireMemory(voxelBytes, "the MetaImage '" + file.string() + "' (DimSize " +
                                  quoteExcerpt(header["DimSize"]) + ")");
  }
  std::uint64_t expected = voxelBytes;
  if (header["CompressedData"] == "True") {
    if (!header.count("CompressedDataSize")) return;
    expected = static_cast<std::uint64_t>(count("CompressedDataSize"));
  } else if (voxelBytes == 0) {
    return;
  }
  const std::string data = header["ElementDataFile"];
  std::error_code ec;
  std::uintmax_t available = 0;
  if (data == "LOCAL") {
    const std::uintmax_t size = fs::file_size(file, ec);
    available = size - std::min(size, static_cast<std::uintmax_t>(headerEnd));
  } else if (data.find('%') == std::string::npos && data.rfind("LIST", 0) != 0) {
    const fs::path dataFile = file.parent_path() / data;
    if (!fs::exists(dataFile, ec)) {
      throw Error("the MetaImage data file '" + data + "' is missing", fileAt(file));
    }
    available = fs::file_size(dataFile, ec);
  } else {
    return;  // slice lists and patterns: VTK's reader checks them
  }
  if (!ec && available < expected) {
    throw Error("the MetaImage data is short: " + std::to_string(available) +
                    " bytes where the header describes " + std::to_string(expected),
                fileAt(file));
  }
}

// VTK 9.1's MetaImage reader ignores the orientation: apply TransformMatrix (also spelled
// Rotation or Orientation) here, for 2D (4 numbers) and 3D (9) images. MetaIO lists the axes'
// direction vectors one after another (ITK writes its direction matrix transposed), and Offset
// (or Position, Origin) is the first voxel's centre. A 2D image is one slice whose normal
// completes its axes and whose thickness is its smaller pixel size (as for NRRD and TIFF).
void placeMetaImage(Volume& volume, const std::map<std::string, std::string>& header, int nDims,
                    const fs::path& file) {
  const int n = nDims == 2 ? 2 : 3;
  glm::dvec3 spacing = volume.spacing();
  if (n == 2) spacing.z = std::min(spacing.x, spacing.y);
  glm::dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  bool oriented = false;
  for (const char* key : {"TransformMatrix", "Rotation", "Orientation"}) {
    const auto it = header.find(key);
    if (it == header.end()) continue;
    const std::vector<double> m = numbersOf(it->second);
    if (m.size() != static_cast<std::size_t>(n * n)) {
      throw Error(std::string(key) + " needs " + std::to_string(n * n) + " numbers for a " +
                      std::to_string(n) + "D image, got " + std::to_string(m.size()),
                  fileAt(file));
    }
    for (int c = 0; c < n; ++c) {
      glm::dvec3 axis(0.0);
      for (int r = 0; r < n; ++r) axis[r] = m[static_cast<std::size_t>(n * c + r)];
      if (!(glm::length(axis) > 1e-9))
        throw Error(std::string(key) + " has a zero axis", fileAt(file));
      axes[c] = glm::normalize(axis);
    }
    oriented = true;
    break;
  }
  if (n == 2) {
    const glm::dvec3 normal = glm::cross(axes[0], axes[1]);
    if (!(glm::length(normal) > 1e-9)) throw Error("the two image axes are parallel", fileAt(file));
    axes[2] = glm::normalize(normal);
  }
  volume.setSpacing(spacing);
  if (!oriented && n == 3) return;  // VTK placed it: origin and spacing, identity axes
  glm::dvec3 offset(0.0);
  for (const char* o : {"Offset", "Position", "Origin"}) {
    if (const auto oi = header.find(o); oi != header.end()) {
      const std::vector<double> v = numbersOf(oi->second);
      if (v.size() == static_cast<std::size_t>(n)) offset = {v[0], v[1], n == 3 ? v[2] : 0.0};
      break;
    }
  }
  glm::dmat4 model(1.0);
  for (int c = 0; c < 3; ++c) model[c] = glm::dvec4(axes[c], 0.0);
  const glm::dvec3 corner =
      offset - 0.5 * (axes[0] * spacing.x + axes[1] * spacing.y + axes[2] * spacing.z);
  model[3] = glm::dvec4(corner, 1.0);
  volume.setModelMatrix(model);
}

// VTK 9.1's DICOM parser dereferences the value of an element it reads without looking at its
// length or value representation: a BitsAllocated of VR 'U~' and undefined length crashed it
// (tests/vtk/damaged-dicom). So the elements it
// reads as numbers are checked first, over the file's data elements up to the pixel data in the
// transfer syntax the meta group names. A walk stops at an element of undefined length (a
// sequence or encapsulated pixel data), which the elements VTK reads do not follow in practice.
void checkDicomElements(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string b(std::size_t{4} << 20, '\0');
  in.read(b.data(), static_cast<std::streamsize>(b.size()));
  b.resize(static_cast<std::size_t>(in.gcount()));
  std::size_t pos = b.size() >= 132 && b.compare(128, 4, "DICM") == 0 ? 132 : 0;
  auto u16 = [&](std::size_t at, bool big) {
    const auto x = static_cast<unsigned char>(b[at]), y = static_cast<unsigned char>(b[at + 1]);
    return static_cast<std::uint16_t>(big ? (x << 8) | y : (y << 8) | x);
  };
  auto u32 = [&](std::size_t at, bool big) {
    return big ? (std::uint32_t{u16(at, true)} << 16) | u16(at + 2, true)
               : (std::uint32_t{u16(at + 2, false)} << 16) | u16(at, false);
  };
  static const std::set<std::string> longVrs = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                                "SV", "UC", "UN", "UR", "UT", "UV"};
  // (group, element) -> its value representation and name: VTK reads these as numbers.
  struct Needed {
    const char* vr;
    const char* name;
  };
  static const std::map<std::pair<int, int>, Needed> needed = {
      {{0x0028, 0x0002}, {"US", "SamplesPerPixel"}},
      {{0x0028, 0x0010}, {"US", "Rows"}},
      {{0x0028, 0x0011}, {"US", "Columns"}},
      {{0x0028, 0x0100}, {"US", "BitsAllocated"}},
      {{0x0028, 0x0103}, {"US", "PixelRepresentation"}},
      {{0x0028, 0x0030}, {"DS", "PixelSpacing"}},
      {{0x0020, 0x0032}, {"DS", "ImagePositionPatient"}},
      {{0x0020, 0x0037}, {"DS", "ImageOrientationPatient"}}};
  // The meta group (explicit VR little endian) names the transfer syntax of the rest.
  const std::size_t start = pos;
  std::string syntax;
  while (pos + 8 <= b.size() && u16(pos, false) == 0x0002) {
    const std::string vr = b.substr(pos + 4, 2);
    const bool isLong = longVrs.count(vr) > 0;
    if (isLong && pos + 12 > b.size()) break;
    const std::uint64_t length = isLong ? u32(pos + 8, false) : u16(pos + 6, false);
    const std::size_t value = pos + (isLong ? 12 : 8);
    if (length == 0xFFFFFFFFu) break;
    if (u16(pos + 2, false) == 0x0010 && (length == 0 || value + length > b.size())) {
      throw Error(
          "the DICOM element (0002,0010) TransferSyntaxUID is empty or runs past the "
          "end: this file is damaged",
          fileAt(file));
    }
    if (u16(pos + 2, false) == 0x0010) {
      syntax = b.substr(value, static_cast<std::size_t>(length));
      while (!syntax.empty() && (syntax.back() == '\0' || syntax.back() == ' ')) syntax.pop_back();
    }
    pos = static_cast<std::size_t>(value + length);
  }
  if (syntax == "1.2.840.10008.1.2.1.99") return;  // deflated: no elements to walk
  // The data set, walked as the syntax says and as explicit little endian (VTK 9.1 reads a file
  // whose syntax says big endian that way): a damaged element VTK reads either way is refused.
  auto walk = [&](bool explicitVr, bool big) {
    for (std::size_t at = pos; at + 8 <= b.size();) {
      const int group = u16(at, big), element = u16(at + 2, big);
      std::uint64_t length = 0;
      std::size_t value = 0;
      std::string vr;
      if (explicitVr) {
        vr = b.substr(at + 4, 2);
        if (longVrs.count(vr)) {
          if (at + 12 > b.size()) return;
          length = u32(at + 8, big);
          value = at + 12;
        } else {
          length = u16(at + 6, big);
          value = at + 8;
        }
      } else {
        length = u32(at + 4, big);
        value = at + 8;
      }
      if (group == 0x7FE0) return;
      if (const auto n = needed.find({group, element}); n != needed.end()) {
        char tag[16];
        std::snprintf(tag, sizeof tag, "(%04X,%04X)", group, element);
        const std::string what = std::string("the DICOM element ") + tag + " " + n->second.name;
        const std::size_t least = std::string(n->second.vr) == "US" ? 2 : 1;
        if (!vr.empty() && vr != n->second.vr) {
          throw Error(what + " has the value representation " + quoteExcerpt(vr) +
                          " where DICOM says " + n->second.vr + ": this file is damaged",
                      fileAt(file));
        }
        if (length < least || length == 0xFFFFFFFFu || value + length > b.size()) {
          throw Error(what + " is empty or runs past the end: this file is damaged", fileAt(file));
        }
      }
      if (length == 0xFFFFFFFFu) return;
      at = static_cast<std::size_t>(value + length);
    }
  };
  const bool preamble = start == 132;
  const bool declaredExplicit = preamble ? syntax != "1.2.840.10008.1.2" : false;
  const bool declaredBig = syntax == "1.2.840.10008.1.2.2";
  walk(declaredExplicit, declaredBig);
  if (!declaredExplicit || declaredBig) walk(true, false);
}

}  // namespace

std::shared_ptr<Volume> readLegacyVtkVolume(const fs::path& file) {
  requireFile(file);
  vtkNew<vtkStructuredPointsReader> reader;
  reader->SetFileName(file.c_str());
  if (!reader->OpenVTKFile() || !reader->ReadHeader()) {
    reader->CloseVTKFile();
    throw Error("not a legacy VTK file (no '# vtk DataFile' header)", fileAt(file));
  }
  reader->CloseVTKFile();
  if (!reader->IsFileStructuredPoints()) {
    throw Error("this legacy VTK file holds no image data: voxflow reads DATASET STRUCTURED_POINTS",
                fileAt(file));
  }
  auto volume = convert(runReader(reader.Get(), file, "legacy VTK"), file);
  volume->mutableSource().format = "legacy VTK";
  volume->mutableSource().reader = "VTK vtkStructuredPointsReader";
  return volume;
}

std::shared_ptr<Volume> readMetaImageVolume(const fs::path& file, const io::ReadOptions& options) {
  requireFile(file);
  // Our own look at the whole header first (up to ElementDataFile, as metaio reads it, not
  // only the leading "Key = value" lines): metaio copies every key into a 255-byte field name
  // (strcpy), loops for minutes on NDims = -3 and counts voxels in a 32-bit int.
  std::map<std::string, std::vector<std::string>> fields;
  {
    std::ifstream in(file, std::ios::binary);
    std::string line;
    std::size_t read = 0;
    while (read < (std::size_t{1} << 20) && withErrorContext(fileContext(file.string()), [&] {
             return getlineBounded(in, line, read);
           })) {
      const auto eq = line.find('=');
      const std::string key = trim(line.substr(0, eq));
      if (line.substr(0, eq).size() > 250) {
        throw Error("a MetaImage header key is longer than 250 characters: " + quoteExcerpt(key),
                    fileAt(file));
      }
      if (eq != std::string::npos) fields[key].push_back(trim(line.substr(eq + 1)));
      if (key == "ElementDataFile") break;
    }
  }
  for (const char* key : {"NDims", "DimSize", "ElementNumberOfChannels"}) {
    if (fields[key].size() > 1) {
      throw Error(std::string("'") + key + "' is given " + std::to_string(fields[key].size()) +
                      " times in the MetaImage header",
                  fileAt(file));
    }
  }
  if (!fields["NDims"].empty()) {
    const std::string& ndText = fields["NDims"][0];
    const std::vector<double> n = numbersOf(ndText);
    if (n.size() != 1 || !(n[0] >= 1 && n[0] <= 4) || n[0] != std::floor(n[0])) {
      throw Error("NDims must be 1 to 4, got " + quoteExcerpt(ndText), fileAt(file));
    }
    const std::string dsText = fields["DimSize"].empty() ? "" : fields["DimSize"][0];
    const std::vector<double> d = numbersOf(dsText);
    if (d.size() != static_cast<std::size_t>(n[0])) {
      throw Error("DimSize needs NDims = " + std::to_string(static_cast<int>(n[0])) +
                      " positive counts, got " + quoteExcerpt(dsText),
                  fileAt(file));
    }
    double voxels = 1.0;
    for (const double v : d) {
      if (!(v >= 1 && v <= 2147483647.0) || v != std::floor(v)) {
        throw Error("DimSize needs positive counts, got " + quoteExcerpt(dsText), fileAt(file));
      }
      voxels *= v;
    }
    double channels = 1.0;
    if (!fields["ElementNumberOfChannels"].empty()) {
      const std::string& chText = fields["ElementNumberOfChannels"][0];
      const std::vector<double> c = numbersOf(chText);
      if (c.size() != 1 || !(c[0] >= 1 && c[0] <= 256) || c[0] != std::floor(c[0])) {
        throw Error("ElementNumberOfChannels must be 1 to 256, got " + quoteExcerpt(chText),
                    fileAt(file));
      }
      channels = c[0];
    }
    if (voxels * channels > 2147483647.0) {
      throw Error("the MetaImage holds " + std::to_string(static_cast<long long>(voxels)) +
                      " voxels of " + std::to_string(static_cast<int>(channels)) +
                      " channels, more than VTK's MetaImage reader can count (2^31 - 1)",
                  fileAt(file));
    }
  }
  std::streamoff headerEnd = -1;
  const auto header = metaImageHeader(file, headerEnd);
  checkMetaImageSize(file, header, headerEnd);
  vtkNew<vtkMetaImageReader> reader;
  if (!reader->CanReadFile(file.c_str())) {
    throw Error("not a MetaImage file (no ObjectType/NDims header VTK recognises)", fileAt(file));
  }
  const int nDims =
      fields["NDims"].empty() ? 3 : static_cast<int>(numbersOf(fields["NDims"][0])[0]);
  int channels = 1;
  if (!fields["ElementNumberOfChannels"].empty()) {
    const std::string& text = fields["ElementNumberOfChannels"][0];
    const std::vector<double> c = numbersOf(text);
    if (c.size() != 1 || !(c[0] >= 1 && c[0] <= 256) || c[0] != std::floor(c[0])) {
      throw Error("ElementNumberOfChannels must be 1 to 256, got " + quoteExcerpt(text),
                  fileAt(file));
    }
    channels = static_cast<int>(c[0]);
  }
  const std::string elementType = header.count("ElementType") ? header.at("ElementType") : "";
  if (channels > 1 && options.component.kind == io::ComponentChoice::Kind::Scalar) {
    throw options.component.needsChoice(channels, file.string() + " (" + elementType + ")");
  }
  reader->SetFileName(file.c_str());
  std::shared_ptr<Volume> volume;
  try {
    volume = volumeFromImageData(runReader(reader.Get(), file, "MetaImage"), options.component);
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
  placeMetaImage(*volume, header, nDims, file);
  SourceDescription& d = volume->mutableSource();
  d.format = "MetaImage";
  d.reader = "VTK vtkMetaImageReader";
  d.storedType = elementType;
  d.frame = AnatomicalFrame::LPS;  // ITK writes MetaImage geometry in DICOM's patient frame
  d.components = channels;
  if (channels > 1) d.notes.push_back(options.component.describe(channels));
  if (nDims == 2) d.notes.push_back("a 2D image, read as one slice");
  return volume;
}

std::shared_ptr<Volume> readDicomVolume(const fs::path& path) {
  requireFile(path);
  // VTK 9.1's reader orders a folder's slices by file name or z alone, and reports one slice's
  // position for the whole series; so each file is read on its own (pixels, position,
  // orientation, spacing) and the slices are stacked here along their normal.
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file() && io::isDicomFile(e.path())) files.push_back(e.path());
    }
    if (files.empty()) throw Error("the folder holds no DICOM files", fileAt(path));
  } else {
    files.push_back(path);
  }
  struct Slice {
    std::shared_ptr<Volume> pixels;
    glm::dvec3 position, row, col;
    fs::path file;
  };
  std::vector<Slice> slices;
  for (const fs::path& f : files) {
    checkDicomElements(f);
    vtkNew<vtkDICOMImageReader> reader;
    reader->SetFileName(f.c_str());
    vtkImageData* image = runReader(reader.Get(), f, "DICOM");
    Slice s;
    s.pixels = convert(image, f);
    if (s.pixels->dimensions().z != 1) throw Error("a multi-frame DICOM file", fileAt(f));
    const float* o = reader->GetImageOrientationPatient();
    const float* p = reader->GetImagePositionPatient();
    s.position = {p[0], p[1], p[2]};
    s.row = {o[0], o[1], o[2]};
    s.col = {o[3], o[4], o[5]};
    if (!(glm::length(s.row) > 0.5 && glm::length(s.col) > 0.5)) {
      s.row = {1, 0, 0};  // no ImageOrientationPatient: the identity
      s.col = {0, 1, 0};
    }
    s.row = glm::normalize(s.row);
    s.col = glm::normalize(s.col);
    s.file = f;
    slices.push_back(std::move(s));
  }
  const Slice& first = slices.front();
  const glm::ivec3 sliceDims = first.pixels->dimensions();
  const glm::dvec3 normal = glm::normalize(glm::cross(first.row, first.col));
  for (const Slice& s : slices) {
    if (s.pixels->dimensions() != sliceDims || s.pixels->format() != first.pixels->format()) {
      throw Error("its slices differ in size or pixel type from " + first.file.filename().string(),
                  fileAt(s.file));
    }
    if (glm::length(s.row - first.row) > 1e-3 || glm::length(s.col - first.col) > 1e-3) {
      throw Error("its orientation differs from " + first.file.filename().string() +
                      "'s: more than one series in the folder?",
                  fileAt(s.file));
    }
  }
  std::sort(slices.begin(), slices.end(), [&](const Slice& a, const Slice& b) {
    return glm::dot(a.position, normal) < glm::dot(b.position, normal);
  });
  // DICOM's PixelSpacing is (between rows, between columns), that is (y, x); VTK 9.1's reader
  // takes the first value as x.
  glm::dvec3 spacing = first.pixels->spacing();
  std::swap(spacing.x, spacing.y);
  const int n = static_cast<int>(slices.size());
  if (n > 1) {
    // The smallest gap is the slice distance; a larger one means missing slices.
    std::vector<double> gaps;
    for (int k = 1; k < n; ++k) {
      gaps.push_back(glm::dot(slices[k].position - slices[k - 1].position, normal));
    }
    spacing.z = *std::min_element(gaps.begin(), gaps.end());
    if (!(spacing.z > 1e-6)) {
      throw Error("two slices lie at the same position along the normal", fileAt(path));
    }
    for (int k = 1; k < n; ++k) {
      if (gaps[static_cast<std::size_t>(k - 1)] > 1.01 * spacing.z) {
        throw Error("the slices are not evenly spaced (" +
                        std::to_string(gaps[static_cast<std::size_t>(k - 1)]) + " mm before " +
                        slices[static_cast<std::size_t>(k)].file.filename().string() + ", " +
                        std::to_string(spacing.z) + " mm elsewhere): missing slices?",
                    fileAt(path));
      }
    }
  }
  // Stack: x along the rows, y down the columns (VTK flipped each slice's rows: undo that),
  // z along the normal.
  const std::size_t bpv = bytesPerVoxel(first.pixels->format());
  const std::size_t rowBytes = static_cast<std::size_t>(sliceDims.x) * bpv;
  const std::size_t sliceBytes = rowBytes * static_cast<std::size_t>(sliceDims.y);
  requireMemory(checkedProduct({static_cast<std::int64_t>(sliceBytes), n}, path.string()),
                "the DICOM series '" + path.string() + "'");
  std::vector<std::byte> bytes(sliceBytes * static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const std::byte* src = slices[k].pixels->data();
    for (int j = 0; j < sliceDims.y; ++j) {
      std::copy_n(src + static_cast<std::size_t>(sliceDims.y - 1 - j) * rowBytes, rowBytes,
                  bytes.data() + k * sliceBytes + static_cast<std::size_t>(j) * rowBytes);
    }
  }
  auto volume = std::make_shared<Volume>(glm::ivec3(sliceDims.x, sliceDims.y, n),
                                         first.pixels->format(), std::move(bytes));
  volume->setSpacing(spacing);
  glm::dmat4 model(1.0);
  model[0] = glm::dvec4(first.row, 0.0);
  model[1] = glm::dvec4(first.col, 0.0);
  model[2] = glm::dvec4(normal, 0.0);
  // ImagePositionPatient is the centre of the first slice's top-left voxel.
  const glm::dvec3 corner =
      slices.front().position -
      0.5 * (first.row * spacing.x + first.col * spacing.y + normal * spacing.z);
  model[3] = glm::dvec4(corner, 1.0);
  volume->setModelMatrix(model);
  SourceDescription& d = volume->mutableSource();
  d.format = "DICOM";
  d.reader = "VTK vtkDICOMImageReader, slices stacked by voxflow";
  d.storedType = toString(first.pixels->format());
  d.frame = AnatomicalFrame::LPS;  // DICOM's patient coordinates
  if (n > 1) d.notes.push_back(std::to_string(n) + " slices");
  volume->computeRanges();
  return volume;
}

void registerReaders() {
  auto ext = [](const fs::path& f) {
    std::string e = f.extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
  };
  io::registerVolumeReader(
      {"legacy VTK (VTK)", [ext](const fs::path& f) { return ext(f) == ".vtk"; },
       [](const fs::path& f, const io::ReadOptions&) { return readLegacyVtkVolume(f); }});
  io::registerVolumeReader({"VTK XML image data (VTK)",
                            [ext](const fs::path& f) { return ext(f) == ".vti"; }, readVtiVolume});
  io::registerVolumeReader(
      {"MetaImage (VTK)", [ext](const fs::path& f) { return ext(f) == ".mha" || ext(f) == ".mhd"; },
       readMetaImageVolume});
  io::registerVolumeReader(
      {"DICOM (VTK)",
       [ext](const fs::path& f) { return ext(f) == ".dcm" || io::isDicomSeriesFolder(f); },
       [](const fs::path& f, const io::ReadOptions&) { return readDicomVolume(f); }});
}

}  // namespace voxflow::vtk

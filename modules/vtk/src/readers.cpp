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
}

}  // namespace voxflow::vtk

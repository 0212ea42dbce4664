// VTK XML image data (.vti) through VTK's own reader (vtkXMLImageDataReader): every encoding
// (ascii, inline base64, appended raw or base64), compressor (zlib, LZ4, LZMA), data type and
// byte order VTK writes, point or cell data. In front of it, a walk over the XML header and the
// data arrays' block headers checks every size the file states against what the file can hold
// and the memory budget, as for the other libraries' formats (docs/dependencies.md): VTK
// allocates what a header says before reading it.
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataReader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/vtk/image_data.hpp"
#include "voxflow/vtk/readers.hpp"
#include "vtk_messages.hpp"

namespace voxflow::vtk {

namespace fs = std::filesystem;

namespace {

ErrorContext fileAt(const fs::path& file) {
  return fileContext(file.string());
}

std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re("\\b" + name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : std::string();
}

std::size_t typeBytes(const std::string& type) {
  static const std::vector<std::pair<std::string, std::size_t>> sizes = {
      {"Int8", 1},   {"UInt8", 1}, {"Int16", 2},  {"UInt16", 2},  {"Int32", 4},
      {"UInt32", 4}, {"Int64", 8}, {"UInt64", 8}, {"Float32", 4}, {"Float64", 8}};
  for (const auto& [name, bytes] : sizes) {
    if (name == type) return bytes;
  }
  return 0;
}

// The bytes of a data array's stream: raw from a file offset, or base64 from there (VTK's
// appended base64 and inline binary data), decoded only as far as asked.
class StreamBytes {
 public:
  StreamBytes(const fs::path& file, std::uint64_t at, bool base64, std::uint64_t end)
      : in_(file, std::ios::binary), base64_(base64), end_(end) {
    in_.seekg(static_cast<std::streamoff>(at));
    at_ = at;
  }
  // The next `n` decoded bytes, or fewer at the end of the stream.
  std::vector<unsigned char> read(std::size_t n) {
    std::vector<unsigned char> out;
    if (!base64_) {
      const std::uint64_t left = end_ > at_ ? end_ - at_ : 0;
      out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(n, left)));
      in_.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()));
      out.resize(static_cast<std::size_t>(in_.gcount()));
      at_ += out.size();
      return out;
    }
    static const std::string alphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::uint32_t acc = 0;
    int have = 0;
    while (out.size() < n && at_ < end_) {
      const int c = in_.get();
      if (c == EOF) break;
      ++at_;
      if (std::isspace(c)) continue;
      if (c == '<') break;  // the end of an inline array
      const auto k = c == '=' ? 0 : alphabet.find(static_cast<char>(c));
      if (k == std::string::npos) break;
      acc = (acc << 6) | static_cast<std::uint32_t>(k);
      if (++have == 4) {
        for (int i = 2; i >= 0 && out.size() < n; --i) {
          out.push_back(static_cast<unsigned char>((acc >> (8 * i)) & 0xff));
        }
        acc = 0;
        have = 0;
      }
    }
    return out;
  }
  // Decoded bytes that could still follow, at most (3 per 4 base64 characters).
  std::uint64_t capacity() const {
    const std::uint64_t left = end_ > at_ ? end_ - at_ : 0;
    return base64_ ? left / 4 * 3 + 3 : left;
  }

 private:
  std::ifstream in_;
  bool base64_;
  std::uint64_t end_;
  std::uint64_t at_ = 0;
};

std::uint64_t word(const std::vector<unsigned char>& b, std::size_t k, std::size_t width,
                   bool bigEndian) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < width; ++i) {
    const std::size_t at = k * width + (bigEndian ? i : width - 1 - i);
    v = (v << 8) | b[at];
  }
  return v;
}

// What the XML part of a .vti says about sizes: the frame of its data streams and the extent.
struct VtiHeader {
  std::string xml;  // up to the appended data's '_' marker, or the whole file (inline data)
  std::uint64_t fileSize = 0;
  bool bigEndian = false;
  std::size_t headerWord = 4;  // UInt32 or UInt64 size words
  std::string compressor;
  std::uint64_t points = 0, cells = 0;
  std::size_t appendedAt = std::string::npos;  // the <AppendedData> element
  std::uint64_t appendedData = 0;              // the byte after its '_'
  bool appendedBase64 = false;
  std::size_t cellDataAt = std::string::npos;

  std::string tagAt(std::size_t at) const { return xml.substr(at, xml.find('>', at) - at + 1); }
  // The most one compressed byte can become: zlib's deflate 1032:1, LZ4 255:1; LZMA has no
  // small bound and is held to the memory budget alone.
  double ratio() const {
    return compressor.empty()                      ? 1.0
           : compressor == "vtkZLibDataCompressor" ? 1032.0
           : compressor == "vtkLZ4DataCompressor"  ? 255.0
                                                   : 1e300;
  }
};

VtiHeader readVtiHeader(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw Error(fs::exists(file, ec) ? "not a regular file" : "volume file not found",
                fileAt(file));
  }
  VtiHeader h;
  h.fileSize = fs::file_size(file, ec);
  {
    std::ifstream in(file, std::ios::binary);
    std::string chunk(1 << 16, '\0');
    while (in) {
      in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      h.xml.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
      const auto appended = h.xml.find("<AppendedData");
      if (appended != std::string::npos &&
          h.xml.find('_', h.xml.find('>', appended)) != std::string::npos) {
        break;
      }
      requireMemory(h.xml.size(), "the XML of '" + file.string() + "'");
    }
  }
  const auto vtkAt = h.xml.find("<VTKFile");
  if (vtkAt == std::string::npos || attribute(h.tagAt(vtkAt), "type") != "ImageData") {
    throw Error("not a VTK XML ImageData file (no <VTKFile type=\"ImageData\">)", fileAt(file));
  }
  const std::string vtkTag = h.tagAt(vtkAt);
  h.bigEndian = attribute(vtkTag, "byte_order") == "BigEndian";
  h.headerWord = attribute(vtkTag, "header_type") == "UInt64" ? 8 : 4;
  h.compressor = attribute(vtkTag, "compressor");
  const auto imageAt = h.xml.find("<ImageData");
  if (imageAt == std::string::npos) throw Error("no <ImageData> element", fileAt(file));
  std::istringstream extentText(attribute(h.tagAt(imageAt), "WholeExtent"));
  std::vector<double> extent;
  for (double x; extentText >> x;) extent.push_back(x);
  if (extent.size() != 6) throw Error("WholeExtent needs six integers", fileAt(file));
  std::int64_t points[3], cells[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = extent[static_cast<std::size_t>(2 * a)];
    const double hi = extent[static_cast<std::size_t>(2 * a + 1)];
    if (lo != std::floor(lo) || hi != std::floor(hi) || std::abs(lo) > 2.0e9 ||
        std::abs(hi) > 2.0e9 || hi < lo) {
      throw Error("WholeExtent must be integers within +-2e9, each low <= high", fileAt(file));
    }
    points[a] = static_cast<std::int64_t>(hi - lo) + 1;
    cells[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(hi - lo));
  }
  // Every piece lies inside the whole extent (VTK reads outside it into the arrays otherwise).
  for (std::size_t at = h.xml.find("<Piece"); at != std::string::npos;
       at = h.xml.find("<Piece", at + 1)) {
    std::istringstream pieceText(attribute(h.tagAt(at), "Extent"));
    std::vector<double> piece;
    for (double x; pieceText >> x;) piece.push_back(x);
    if (piece.size() != 6) throw Error("a <Piece> needs an Extent of six integers", fileAt(file));
    for (int a = 0; a < 3; ++a) {
      const double lo = piece[static_cast<std::size_t>(2 * a)],
                   hi = piece[static_cast<std::size_t>(2 * a + 1)];
      if (lo < extent[static_cast<std::size_t>(2 * a)] ||
          hi > extent[static_cast<std::size_t>(2 * a + 1)] || hi < lo) {
        throw Error("a <Piece> Extent reaches outside the WholeExtent", fileAt(file));
      }
    }
  }
  h.points = checkedProduct({points[0], points[1], points[2]}, file.string() + ": WholeExtent");
  h.cells = checkedProduct({cells[0], cells[1], cells[2]}, file.string() + ": WholeExtent");
  h.appendedAt = h.xml.find("<AppendedData");
  if (h.appendedAt != std::string::npos) {
    h.appendedBase64 = attribute(h.tagAt(h.appendedAt), "encoding") == "base64";
    h.appendedData = h.xml.find('_', h.xml.find('>', h.appendedAt)) + 1;
  }
  h.cellDataAt = h.xml.find("<CellData");
  return h;
}

// A compressed array's block header ([number of blocks, block size, last block size,
// compressed sizes...]) against the array's `expected` bytes and what `stream` can still hold.
void checkBlockHeader(const VtiHeader& h, StreamBytes& stream, std::uint64_t expected,
                      const std::string& what, const fs::path& file) {
  auto cannotHold = [&](std::uint64_t asked, const std::string& part) {
    return Error(what + ": " + part + " needs " + std::to_string(asked) +
                     " bytes, more than the file can hold",
                 fileAt(file));
  };
  const std::size_t w = h.headerWord;
  const auto head = stream.read(3 * w);
  if (head.size() < 3 * w) throw cannotHold(3 * w, "its block header");
  const std::uint64_t blocks = word(head, 0, w, h.bigEndian);
  const std::uint64_t blockSize = word(head, 1, w, h.bigEndian);
  if (blocks > stream.capacity() / w) {
    throw cannotHold(blocks * w, "its block header (" + std::to_string(blocks) + " blocks)");
  }
  // VTK's nominal block size may exceed a small array (the last block says what is used); all
  // blocks but the last are full, and VTK allocates one block's buffer.
  if (blocks > 0)
    requireMemory(blockSize, what + "'s compression block of '" + file.string() + "'");
  if (blocks > 0 &&
      (blockSize == 0 || (blocks - 1) > expected / std::max<std::uint64_t>(blockSize, 1))) {
    throw Error(what + ": its block header's " + std::to_string(blocks) + " blocks of " +
                    std::to_string(blockSize) + " bytes do not fit its " +
                    std::to_string(expected) + " bytes",
                fileAt(file));
  }
  const auto sizes = stream.read(static_cast<std::size_t>(blocks * w));
  if (sizes.size() < blocks * w) throw cannotHold(blocks * w, "its block sizes");
  std::uint64_t compressed = 0;
  for (std::uint64_t k = 0; k < blocks; ++k) {
    compressed = checkedSum(compressed, word(sizes, k, w, h.bigEndian), file.string());
  }
  if (compressed > stream.capacity()) throw cannotHold(compressed, "its compressed blocks");
  if (static_cast<double>(expected) > h.ratio() * static_cast<double>(compressed) + 64.0) {
    throw cannotHold(expected,
                     "its data, from " + std::to_string(compressed) + " compressed bytes,");
  }
}

// One <DataArray> (at `at` in the XML): its bytes against the memory budget and against what
// its stream can hold (ascii needs two characters a value, base64 four per three bytes, a
// compressor at most its format's ratio).
void checkDataArray(const VtiHeader& h, std::size_t at, const fs::path& file) {
  const std::string tag = h.tagAt(at);
  const std::string name = attribute(tag, "Name");
  const std::string what = "the data array " + quoteExcerpt(name.empty() ? "?" : name);
  auto cannotHold = [&](std::uint64_t asked, const std::string& part) {
    return Error(what + ": " + part + " needs " + std::to_string(asked) +
                     " bytes, more than the file can hold",
                 fileAt(file));
  };
  const std::size_t bytes = typeBytes(attribute(tag, "type"));
  if (bytes == 0) {
    throw Error(what + " has the type " + quoteExcerpt(attribute(tag, "type")) +
                    " (VTK's types: Int8 to UInt64, Float32, Float64)",
                fileAt(file));
  }
  const std::string componentsText = attribute(tag, "NumberOfComponents");
  const double components = componentsText.empty() ? 1.0 : std::atof(componentsText.c_str());
  if (!(components >= 1 && components <= 65536) || components != std::floor(components)) {
    throw Error(what + " has NumberOfComponents " + quoteExcerpt(componentsText), fileAt(file));
  }
  const bool cellData = h.cellDataAt != std::string::npos && at > h.cellDataAt;
  const std::uint64_t values =
      checkedProduct({static_cast<std::int64_t>(cellData ? h.cells : h.points),
                      static_cast<std::int64_t>(components)},
                     file.string());
  const std::uint64_t expected = checkedProduct(
      {static_cast<std::int64_t>(values), static_cast<std::int64_t>(bytes)}, file.string());
  requireMemory(expected, what + " of '" + file.string() + "'");
  const std::string format = attribute(tag, "format");
  if (format == "ascii") {
    const std::size_t end = h.xml.find("</DataArray>", at);
    const std::uint64_t chars = (end == std::string::npos ? h.xml.size() : end) - at;
    if (values > chars / 2 + 1) throw cannotHold(values * 2 - 1, "its ascii values");
    return;
  }
  std::uint64_t start = 0, end = h.fileSize;
  bool base64 = true;
  if (format == "binary") {
    start = h.xml.find('>', at) + 1;
    const std::size_t close = h.xml.find("</DataArray>", at);
    end = close == std::string::npos ? h.xml.size() : close;
  } else if (format == "appended") {
    if (h.appendedAt == std::string::npos) {
      throw Error(what + " is appended but there is no <AppendedData>", fileAt(file));
    }
    const std::string offsetText = attribute(tag, "offset");
    const double offset = std::atof(offsetText.c_str());
    if (!(offset >= 0) || offset > static_cast<double>(h.fileSize)) {
      throw Error(what + " has the offset " + quoteExcerpt(offsetText) + " beyond the file",
                  fileAt(file));
    }
    start = h.appendedData + static_cast<std::uint64_t>(offset);
    base64 = h.appendedBase64;
  } else {
    throw Error(what + " has the format " + quoteExcerpt(format) + " (ascii, binary, appended)",
                fileAt(file));
  }
  StreamBytes stream(file, start, base64, end);
  if (!h.compressor.empty()) {
    checkBlockHeader(h, stream, expected, what, file);
    return;
  }
  const auto size = stream.read(h.headerWord);
  if (size.size() < h.headerWord) throw cannotHold(h.headerWord, "its size header");
  const std::uint64_t stated = word(size, 0, h.headerWord, h.bigEndian);
  if (stated > stream.capacity()) throw cannotHold(stated, "its data");
}

// Every size a .vti states, checked before VTK allocates it: the extent's voxel count and
// each data array's bytes and block header.
void checkVtiSizes(const fs::path& file) {
  const VtiHeader h = readVtiHeader(file);
  for (std::size_t at = h.xml.find("<DataArray"); at != std::string::npos && at < h.appendedAt;
       at = h.xml.find("<DataArray", at + 1)) {
    checkDataArray(h, at, file);
  }
}

// Cell data as point data of the cell centres: one fewer sample per axis, shifted half a cell.
vtkSmartPointer<vtkImageData> cellCentres(vtkImageData* image, vtkDataArray* cells) {
  int extent[6];
  image->GetExtent(extent);
  double origin[3], spacing[3];
  image->GetOrigin(origin);
  image->GetSpacing(spacing);
  const double* d = image->GetDirectionMatrix()->GetData();
  auto out = vtkSmartPointer<vtkImageData>::New();
  for (int a = 0; a < 3; ++a) {
    if (extent[2 * a + 1] > extent[2 * a]) {
      --extent[2 * a + 1];
      for (int r = 0; r < 3; ++r) origin[r] += d[3 * r + a] * 0.5 * spacing[a];
    }
  }
  out->SetExtent(extent);
  out->SetOrigin(origin);
  out->SetSpacing(spacing);
  out->SetDirectionMatrix(image->GetDirectionMatrix());
  out->GetPointData()->SetScalars(cells);
  return out;
}

}  // namespace

std::shared_ptr<Volume> readVtiVolume(const fs::path& file, const io::ReadOptions& options) {
  checkVtiSizes(file);
  vtkNew<vtkXMLImageDataReader> reader;
  vtkNew<detail::MessageCollector> messages;
  reader->AddObserver(vtkCommand::ErrorEvent, messages);
  reader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, messages);
  if (!reader->CanReadFile(file.c_str())) {
    throw Error("not a VTK XML ImageData file VTK's reader accepts", fileAt(file));
  }
  reader->SetFileName(file.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (!messages->errors.empty()) {
    throw Error("VTK's XML image data reader failed: " + messages->errors, fileAt(file));
  }
  if (!image || image->GetNumberOfPoints() == 0) {
    throw Error("VTK's XML image data reader found no image", fileAt(file));
  }
  // The point scalars (else the first point array); else the cell scalars (else the first
  // cell array), as point data at the cell centres.
  vtkPointData* points = image->GetPointData();
  vtkCellData* cells = image->GetCellData();
  vtkDataArray* array = points->GetScalars() ? points->GetScalars() : points->GetArray(0);
  const bool cellData = array == nullptr;
  if (cellData) array = cells->GetScalars() ? cells->GetScalars() : cells->GetArray(0);
  if (!array) throw Error("the image has no point or cell data arrays", fileAt(file));
  const std::string name = array->GetName() ? array->GetName() : "";
  const int components = array->GetNumberOfComponents();
  if (components > 1 && options.component.kind == io::ComponentChoice::Kind::Scalar) {
    throw options.component.needsChoice(components,
                                        file.string() + " (the array " + quoteExcerpt(name) + ")");
  }
  vtkSmartPointer<vtkImageData> source = image;
  if (cellData) source = cellCentres(image, array);
  std::shared_ptr<Volume> volume;
  try {
    volume = volumeFromImageData(source, options.component,
                                 cellData || name.empty() ? nullptr : name.c_str());
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
  SourceDescription& d = volume->mutableSource();
  d.format = "VTK XML image data";
  d.reader = "VTK vtkXMLImageDataReader";
  d.storedType = array->GetDataTypeAsString();
  d.components = array->GetNumberOfComponents();
  if (!name.empty()) d.notes.push_back("the array '" + name + "'");
  if (cellData) d.notes.push_back("cell data, read as point data at the cell centres");
  if (components > 1) d.notes.push_back(options.component.describe(components));
  return volume;
}

}  // namespace voxflow::vtk

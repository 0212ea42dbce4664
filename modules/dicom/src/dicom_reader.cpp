#include "voxflow/dicom/dicom_reader.hpp"

#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmPrivateTag.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmVersion.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "dicom_structure.hpp"
#include "siemens_csa.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/isolated.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/stored_voxels.hpp"

namespace voxflow::dicom {
namespace fs = std::filesystem;

namespace {

ErrorContext fileAt(const fs::path& file) {
  return fileContext(file.string());
}

// ---- Elements as text -------------------------------------------------------------------------
// The values voxflow needs are read from the element bytes and parsed here: GDCM's Attribute<>
// asserts on a value of the wrong representation (an abort on a damaged file).

namespace tag {
const gdcm::Tag imageType(0x0008, 0x0008), modality(0x0008, 0x0060),
    seriesDescription(0x0008, 0x103E), seriesUid(0x0020, 0x000E), seriesNumber(0x0020, 0x0011),
    position(0x0020, 0x0032), orientation(0x0020, 0x0037), sliceThickness(0x0018, 0x0050),
    sliceSpacing(0x0018, 0x0088), frames(0x0028, 0x0008), rows(0x0028, 0x0010),
    columns(0x0028, 0x0011), pixelSpacing(0x0028, 0x0030), intercept(0x0028, 0x1052),
    slope(0x0028, 0x1053), sharedGroups(0x5200, 0x9229), perFrameGroups(0x5200, 0x9230),
    planePosition(0x0020, 0x9113), planeOrientation(0x0020, 0x9116), pixelMeasures(0x0028, 0x9110),
    valueTransformation(0x0028, 0x9145), csaImageHeader(0x0029, 0x1010);
}  // namespace tag

std::string text(const gdcm::DataSet& ds, const gdcm::Tag& t) {
  if (!ds.FindDataElement(t)) return {};
  const gdcm::ByteValue* bv = ds.GetDataElement(t).GetByteValue();
  if (!bv || !bv->GetPointer()) return {};
  std::string s(bv->GetPointer(), bv->GetLength());
  const auto keep = [](char c) { return c != ' ' && c != '\0'; };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), keep));
  s.erase(std::find_if(s.rbegin(), s.rend(), keep).base(), s.end());
  return s;
}

// A DS/IS value ("1.5\-2\3e1"): every value a finite number, or nothing.
std::optional<std::vector<double>> numbers(const std::string& s) {
  std::vector<double> v;
  std::size_t at = 0;
  while (at <= s.size()) {
    const std::size_t end = std::min(s.find('\\', at), s.size());
    std::string item = s.substr(at, end - at);
    item.erase(std::remove(item.begin(), item.end(), ' '), item.end());
    char* stop = nullptr;
    const double x = std::strtod(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(x)) return std::nullopt;
    v.push_back(x);
    at = end + 1;
  }
  return v;
}

std::uint16_t us(const gdcm::DataSet& ds, const gdcm::Tag& t) {
  if (!ds.FindDataElement(t)) return 0;
  const gdcm::ByteValue* bv = ds.GetDataElement(t).GetByteValue();
  if (!bv || bv->GetLength() != 2) return 0;
  const auto* p = reinterpret_cast<const unsigned char*>(bv->GetPointer());
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}

// The first item of sequence `t` of `ds`; the sequence pointer keeps the item alive.
struct Item {
  gdcm::SmartPointer<gdcm::SequenceOfItems> sequence;
  const gdcm::DataSet* set = nullptr;
};
Item item(const gdcm::DataSet& ds, const gdcm::Tag& t, std::size_t index = 1) {
  Item it;
  if (!ds.FindDataElement(t)) return it;
  it.sequence = ds.GetDataElement(t).GetValueAsSQ();
  if (it.sequence && it.sequence->GetNumberOfItems() >= index) {
    it.set = &it.sequence->GetItem(index).GetNestedDataSet();
  }
  return it;
}

// ---- Slices -----------------------------------------------------------------------------------

// Where a slice lies and how its values scale, from the file (or its functional groups).
struct Plane {
  std::optional<glm::dvec3> position;        // ImagePositionPatient: the first voxel's centre
  glm::dvec3 row{1, 0, 0}, column{0, 1, 0};  // ImageOrientationPatient
  bool oriented = false;
  std::optional<glm::dvec2> pixelSpacing;  // (between columns = x, between rows = y)
  io::Scaling scaling;
};

// Reads the plane elements present in `ds` over `plane` (so a per-frame group refines the
// shared one). `what` names the file in errors.
void readPlane(const gdcm::DataSet& ds, Plane& plane, const fs::path& file) {
  auto need = [&](const gdcm::Tag& t, const char* name,
                  std::size_t count) -> std::optional<std::vector<double>> {
    const std::string s = text(ds, t);
    if (s.empty()) return std::nullopt;
    auto v = numbers(s);
    if (!v || v->size() != count) {
      throw Error(std::string("its ") + name + " is " + quoteExcerpt(s) + ": DICOM says " +
                      std::to_string(count) + (count == 1 ? " number" : " numbers"),
                  fileAt(file));
    }
    return v;
  };
  if (auto p = need(tag::position, "ImagePositionPatient (0020,0032)", 3)) {
    plane.position = glm::dvec3((*p)[0], (*p)[1], (*p)[2]);
  }
  if (auto o = need(tag::orientation, "ImageOrientationPatient (0020,0037)", 6)) {
    const glm::dvec3 r((*o)[0], (*o)[1], (*o)[2]), c((*o)[3], (*o)[4], (*o)[5]);
    if (!(glm::length(r) > 0.5 && glm::length(c) > 0.5) ||
        std::abs(glm::dot(glm::normalize(r), glm::normalize(c))) > 1e-3) {
      throw Error("its ImageOrientationPatient (0020,0037) " +
                      quoteExcerpt(text(ds, tag::orientation)) +
                      " is not two perpendicular directions",
                  fileAt(file));
    }
    plane.row = glm::normalize(r);
    plane.column = glm::normalize(c);
    plane.oriented = true;
  }
  if (auto s = need(tag::pixelSpacing, "PixelSpacing (0028,0030)", 2)) {
    if (!((*s)[0] > 0 && (*s)[1] > 0)) {
      throw Error("its PixelSpacing (0028,0030) " + quoteExcerpt(text(ds, tag::pixelSpacing)) +
                      " is not positive",
                  fileAt(file));
    }
    plane.pixelSpacing = glm::dvec2((*s)[1], (*s)[0]);  // DICOM: (between rows, between columns)
  }
  if (auto b = need(tag::intercept, "RescaleIntercept (0028,1052)", 1)) {
    plane.scaling.intercept = (*b)[0];
  }
  if (auto m = need(tag::slope, "RescaleSlope (0028,1053)", 1)) {
    if ((*m)[0] == 0.0) throw Error("its RescaleSlope (0028,1053) is 0", fileAt(file));
    plane.scaling.slope = (*m)[0];
  }
}

// A functional group `group` (a sequence of one item) of frame `frame`: the per-frame one, else
// the shared one.
void readFunctionalGroups(const gdcm::DataSet& ds, std::size_t frame, Plane& plane,
                          const fs::path& file) {
  const Item shared = item(ds, tag::sharedGroups);
  const Item perFrame = item(ds, tag::perFrameGroups, frame + 1);
  for (const gdcm::Tag& group :
       {tag::planeOrientation, tag::pixelMeasures, tag::valueTransformation, tag::planePosition}) {
    for (const Item& level : {shared, perFrame}) {
      if (!level.set) continue;
      const Item g = item(*level.set, group);
      if (g.set) readPlane(*g.set, plane, file);
    }
  }
}

double sliceSpacingOf(const gdcm::DataSet& ds, const fs::path& file) {
  for (const gdcm::Tag& t : {tag::sliceSpacing, tag::sliceThickness}) {
    const auto v = numbers(text(ds, t));
    if (v && v->size() == 1 && (*v)[0] > 0) return (*v)[0];
  }
  Item measures = item(ds, tag::sharedGroups);
  if (measures.set) measures = item(*measures.set, tag::pixelMeasures);
  if (measures.set) return sliceSpacingOf(*measures.set, file);
  return 0.0;
}

bool isMosaic(const gdcm::DataSet& ds) {
  const std::string type = text(ds, tag::imageType);
  std::size_t at = 0;
  while (at <= type.size()) {
    const std::size_t end = std::min(type.find('\\', at), type.size());
    if (type.substr(at, end - at) == "MOSAIC") return true;
    at = end + 1;
  }
  return false;
}

std::map<std::string, std::vector<std::string>> csaImageHeader(const gdcm::DataSet& ds,
                                                               const fs::path& file) {
  const gdcm::PrivateTag csaTag(0x0029, 0x10, "SIEMENS CSA HEADER");
  const gdcm::Tag where =
      ds.FindDataElement(csaTag) ? ds.GetDataElement(csaTag).GetTag() : tag::csaImageHeader;
  if (!ds.FindDataElement(where)) return {};
  const gdcm::ByteValue* bv = ds.GetDataElement(where).GetByteValue();
  if (!bv || !bv->GetPointer()) return {};
  return detail::parseCsaHeader(std::string_view(bv->GetPointer(), bv->GetLength()), file.string());
}

// GDCM's messages go to a string while it reads (GDCM's trace streams are global: one read
// at a time).
std::mutex& gdcmMutex() {
  static std::mutex m;
  return m;
}
bool& childHoldsLock() {
  static bool held = false;
  return held;
}
class GdcmMessages {
 public:
  GdcmMessages() : lock_(gdcmMutex(), std::defer_lock) {
    // In runIsolated's child the lock is held already (by the parent's forking thread).
    if (!childHoldsLock()) lock_.lock();
    gdcm::Trace::SetErrorStream(messages_);
    gdcm::Trace::SetWarningStream(messages_);
    gdcm::Trace::ErrorOn();
    gdcm::Trace::WarningOff();
  }
  ~GdcmMessages() {
    gdcm::Trace::SetErrorStream(std::cerr);
    gdcm::Trace::SetWarningStream(std::cerr);
  }
  GdcmMessages(const GdcmMessages&) = delete;
  GdcmMessages& operator=(const GdcmMessages&) = delete;
  // GDCM's last message, on one line (its messages name its source file and line first).
  std::string last() const {
    std::string s = messages_.str();
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    s = s.substr(s.find_last_of('\n') == std::string::npos ? 0 : s.find_last_of('\n') + 1);
    return s.empty() ? "" : " (GDCM: " + s + ")";
  }

 private:
  std::unique_lock<std::mutex> lock_;
  std::ostringstream messages_;
};

// ---- GDCM's image reader in a child process ----------------------------------------------------
// Debian's GDCM keeps hundreds of assertions in its image interpretation and codecs; a damaged
// file that trips one aborts the process. So the image is decoded in a forked child that sends
// the result through a pipe: its abort is this file's error, not the program's end. (The data
// set itself is parsed in-process, after checkDicomStructure.)

// A flat byte form of what crosses the pipe.
class Packer {
 public:
  void i64(std::int64_t v) { s_.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void f64(double v) { s_.append(reinterpret_cast<const char*>(&v), sizeof v); }
  void str(const std::string& t) {
    i64(static_cast<std::int64_t>(t.size()));
    s_ += t;
  }
  void bytes(const std::vector<std::byte>& b) {
    i64(static_cast<std::int64_t>(b.size()));
    s_.append(reinterpret_cast<const char*>(b.data()), b.size());
  }
  std::string take() { return std::move(s_); }

 private:
  std::string s_;
};
class Unpacker {
 public:
  explicit Unpacker(std::string s) : s_(std::move(s)) {}
  std::int64_t i64() {
    std::int64_t v = 0;
    std::memcpy(&v, need(sizeof v), sizeof v);
    return v;
  }
  double f64() {
    double v = 0;
    std::memcpy(&v, need(sizeof v), sizeof v);
    return v;
  }
  std::string str() {
    const auto n = static_cast<std::size_t>(i64());
    return std::string(need(n), n);
  }
  std::vector<std::byte> bytes() {
    const auto n = static_cast<std::size_t>(i64());
    const char* p = need(n);
    return std::vector<std::byte>(reinterpret_cast<const std::byte*>(p),
                                  reinterpret_cast<const std::byte*>(p) + n);
  }

 private:
  const char* need(std::size_t n) {
    if (n > s_.size() - at_) throw Error("the DICOM reader's child process sent too little");
    const char* p = s_.data() + at_;
    at_ += n;
    return p;
  }
  std::string s_;
  std::size_t at_ = 0;
};

// Runs `work` (GDCM's parsing and decoding of `file`, and what voxflow makes of it) in a forked
// child (voxflow/core/isolated.hpp), forked with GDCM's lock held, so that no other thread holds
// it in the child's copy.
std::string runIsolated(const fs::path& file, const std::function<std::string()>& work) {
  std::unique_lock gdcmLock(gdcmMutex());
  IsolatedOptions options;
  options.library = "GDCM";
  options.cpuSeconds = isolatedCpuSeconds(file.string());
  options.inChild = [] { childHoldsLock() = true; };
  return voxflow::runIsolated(file.string(), options, work);
}

// ---- One file's header ------------------------------------------------------------------------

struct FileHeader {
  fs::path file;
  std::string seriesUid, seriesNumber, seriesDescription, modality;
  int columns = 0, rows = 0;
};

FileHeader readHeaderInProcess(const fs::path& file) {
  GdcmMessages messages;
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.ReadUpToTag(gdcm::Tag(0x7FE0, 0x0010))) {
    throw Error("GDCM cannot read it as DICOM" + messages.last(), fileAt(file));
  }
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  FileHeader h;
  h.file = file;
  h.seriesUid = text(ds, tag::seriesUid);
  h.seriesNumber = text(ds, tag::seriesNumber);
  h.seriesDescription = text(ds, tag::seriesDescription);
  h.modality = text(ds, tag::modality);
  h.columns = us(ds, tag::columns);
  h.rows = us(ds, tag::rows);
  return h;
}

FileHeader readHeader(const fs::path& file) {
  checkDicomStructure(file);
  Unpacker u(runIsolated(file, [&] {
    const FileHeader h = readHeaderInProcess(file);
    Packer p;
    for (const std::string* t : {&h.seriesUid, &h.seriesNumber, &h.seriesDescription, &h.modality})
      p.str(*t);
    p.i64(h.columns);
    p.i64(h.rows);
    return p.take();
  }));
  FileHeader h;
  h.file = file;
  for (std::string* t : {&h.seriesUid, &h.seriesNumber, &h.seriesDescription, &h.modality})
    *t = u.str();
  h.columns = static_cast<int>(u.i64());
  h.rows = static_cast<int>(u.i64());
  return h;
}

std::vector<fs::path> dicomFilesOf(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("DICOM file or folder not found", fileAt(path));
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(path, ec)) {
    if (e.is_regular_file() && io::isDicomFile(e.path())) files.push_back(e.path());
  }
  if (files.empty()) throw Error("the folder holds no DICOM files", fileAt(path));
  std::sort(files.begin(), files.end());
  return files;
}

struct Series {
  SeriesSummary summary;
  std::vector<fs::path> files;
};

std::vector<Series> groupSeries(const fs::path& path) {
  std::map<std::string, Series> byUid;
  for (const fs::path& f : dicomFilesOf(path)) {
    const FileHeader h = readHeader(f);
    Series& s = byUid[h.seriesUid];
    if (s.files.empty()) {
      s.summary = {h.seriesUid, h.seriesNumber, h.seriesDescription, h.modality, 0,
                   h.columns,   h.rows};
    }
    s.files.push_back(f);
    ++s.summary.files;
  }
  std::vector<Series> all;
  for (auto& [uid, s] : byUid) all.push_back(std::move(s));
  std::stable_sort(all.begin(), all.end(), [](const Series& a, const Series& b) {
    return std::atof(a.summary.number.c_str()) < std::atof(b.summary.number.c_str());
  });
  return all;
}

std::string listing(const std::vector<Series>& series) {
  std::string s;
  for (const Series& x : series) s += "\n  " + x.summary.label();
  return s;
}

const Series& chooseSeries(const std::vector<Series>& series, const std::string& choice,
                           const fs::path& path) {
  if (choice.empty()) {
    if (series.size() == 1) return series.front();
    throw Error("the folder holds " + std::to_string(series.size()) +
                    " DICOM series; set the source's 'series' to the SeriesInstanceUID, "
                    "SeriesNumber or SeriesDescription of one:" +
                    listing(series),
                fileAt(path));
  }
  std::vector<const Series*> hits;
  for (const Series& s : series) {
    if (s.summary.uid == choice || s.summary.number == choice || s.summary.description == choice) {
      hits.push_back(&s);
    }
  }
  if (hits.size() == 1) return *hits.front();
  throw Error(std::string(hits.empty() ? "no" : "more than one") + " DICOM series has " +
                  quoteExcerpt(choice) +
                  " as its SeriesInstanceUID, SeriesNumber or SeriesDescription; the series:" +
                  listing(series),
              fileAt(path));
}

// ---- Pixels -----------------------------------------------------------------------------------

struct Slice {
  fs::path file;
  int index = 0;  // frame or mosaic tile in the file
  Plane plane;
  std::vector<std::byte> pixels;  // columns x rows stored samples, as GDCM decoded them
};

struct Decoded {
  int columns = 0, rows = 0;
  io::StoredType type = io::StoredType::U16;
  int components = 1;
  bool planar = false;
  std::string syntax, photometric;
  bool lossy = false;
  std::vector<Slice> slices;
  std::vector<std::string> notes;
  std::uint64_t heldBytes = 0;  // of the slices so far
};

io::StoredType storedTypeOf(int bitsAllocated, bool isSigned, bool floatPixels,
                            const fs::path& file) {
  switch (bitsAllocated) {
    case 8:
      return isSigned ? io::StoredType::I8 : io::StoredType::U8;
    case 16:
      return isSigned ? io::StoredType::I16 : io::StoredType::U16;
    case 32:
      return floatPixels ? io::StoredType::F32
                         : (isSigned ? io::StoredType::I32 : io::StoredType::U32);
    case 64:
      return floatPixels ? io::StoredType::F64 : io::StoredType::I64;
    default:
      break;
  }
  throw Error("its pixels have " + std::to_string(bitsAllocated) +
                  " bits allocated; voxflow reads 8, 16, 32 and 64",
              fileAt(file));
}

// What GDCM's image reader makes of a file: the pixel description and the decoded pixels.
struct GdcmImage {
  std::int64_t columns = 0, rows = 0, frames = 0, components = 0, bitsAllocated = 0;
  std::int64_t isSigned = 0, floatPixels = 0, planar = 0, lossy = 0;
  std::string photometric, syntax;
  std::vector<std::byte> buffer;
};

GdcmImage decodeWithGdcm(const fs::path& file, std::uint64_t heldBytes) {
  GdcmMessages messages;
  gdcm::ImageReader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) {
    if (!reader.GetFile().GetDataSet().FindDataElement(gdcm::Tag(0x7FE0, 0x0010))) {
      throw Error(
          "it holds no pixel data (7FE0,0010): a DICOM file without an image (a header, "
          "a report, a presentation state)",
          fileAt(file));
    }
    throw Error("GDCM cannot read an image from it" + messages.last(), fileAt(file));
  }
  const gdcm::Image& image = reader.GetImage();
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  const unsigned int* dims = image.GetDimensions();
  GdcmImage g;
  g.columns = dims[0];
  g.rows = dims[1];
  g.frames = image.GetNumberOfDimensions() > 2 ? dims[2] : 1;
  const gdcm::PixelFormat pf = image.GetPixelFormat();
  g.components = pf.GetSamplesPerPixel();
  g.bitsAllocated = pf.GetBitsAllocated();
  g.isSigned = pf.GetPixelRepresentation() == 1;
  g.floatPixels = ds.FindDataElement(gdcm::Tag(0x7FE0, 0x0008)) ||
                  ds.FindDataElement(gdcm::Tag(0x7FE0, 0x0009)) ||
                  pf.GetScalarType() == gdcm::PixelFormat::FLOAT32 ||
                  pf.GetScalarType() == gdcm::PixelFormat::FLOAT64;
  g.planar = g.components > 1 && image.GetPlanarConfiguration() == 1;
  g.lossy = image.IsLossy();
  const char* pi = image.GetPhotometricInterpretation().GetString();
  g.photometric = pi ? pi : "";
  const char* ts = image.GetTransferSyntax().GetString();
  g.syntax = ts ? ts : "unknown";
  if (g.columns < 1 || g.rows < 1 || g.frames < 1 || g.components < 1) {
    throw Error("its image is " + std::to_string(g.columns) + "x" + std::to_string(g.rows) + "x" +
                    std::to_string(g.frames) + " with " + std::to_string(g.components) +
                    " samples per pixel",
                fileAt(file));
  }
  if (g.photometric.rfind("PALETTE", 0) == 0) {
    throw Error("it is a PALETTE COLOR image (indices into a colour table), not a volume of values",
                fileAt(file));
  }
  const std::uint64_t bytes = image.GetBufferLength();
  // The decoded buffer and the slices cut from it, next to the slices of the files before it.
  requireMemory(checkedSum(checkedProduct({static_cast<std::int64_t>(bytes), 2}, file.string()),
                           heldBytes, file.string()),
                "the DICOM series of '" + file.string() + "'");
  g.buffer.resize(bytes);
  if (!image.GetBuffer(reinterpret_cast<char*>(g.buffer.data()))) {
    throw Error(
        "GDCM cannot decode its pixel data (transfer syntax " + g.syntax + ")" + messages.last(),
        fileAt(file));
  }
  return g;
}

// The slices of one file (its frames, or the tiles of a Siemens mosaic) into `out`, which
// describes them. Runs in runIsolated's child.
void decodeSlices(const fs::path& file, Decoded& out) {
  GdcmImage g = decodeWithGdcm(file, out.heldBytes);
  // The data set, for the geometry.
  gdcm::Reader reader;
  {
    GdcmMessages messages;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) throw Error("GDCM cannot read it as DICOM" + messages.last(), fileAt(file));
  }
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  const int columns = static_cast<int>(g.columns), rows = static_cast<int>(g.rows);
  const int frames = static_cast<int>(g.frames), components = static_cast<int>(g.components);
  const io::StoredType type =
      storedTypeOf(static_cast<int>(g.bitsAllocated), g.isSigned != 0, g.floatPixels != 0, file);
  const std::size_t sample = io::storedBytes(type);
  const std::uint64_t bytes = checkedProduct(
      {columns, rows, frames, components, static_cast<std::int64_t>(sample)}, file.string());
  if (g.buffer.size() != bytes) {
    throw Error("GDCM decodes " + std::to_string(g.buffer.size()) + " bytes where " +
                    std::to_string(columns) + "x" + std::to_string(rows) + "x" +
                    std::to_string(frames) + " pixels need " + std::to_string(bytes),
                fileAt(file));
  }
  const std::vector<std::byte>& buffer = g.buffer;
  const bool planar = g.planar != 0;
  const std::string& photometric = g.photometric;

  Plane base;
  readPlane(ds, base, file);
  const bool enhanced = ds.FindDataElement(tag::perFrameGroups);

  // Tiles of a mosaic (docs/dicom.md): a grid of ceil(sqrt(n)) x ceil(sqrt(n)) tiles, slice k
  // at column k % grid, row k / grid; ImagePositionPatient is that of the whole sheet's first
  // voxel, as if it were one image, and the slices follow SliceNormalVector.
  int tileColumns = columns, tileRows = rows, slicesInFile = frames;
  int grid = 1;
  glm::dvec3 sliceNormal = glm::cross(base.row, base.column);
  bool mosaic = false;
  if (isMosaic(ds)) {
    const auto csa = csaImageHeader(ds, file);
    const auto n = detail::csaNumber(csa, "NumberOfImagesInMosaic");
    if (!n) {
      throw Error(
          "it is a Siemens MOSAIC but its CSA image header (0029,1010) gives no "
          "NumberOfImagesInMosaic",
          fileAt(file));
    }
    grid = static_cast<int>(std::ceil(std::sqrt(std::max(*n, 1.0))));
    if (!(*n >= 1 && *n <= 4096) || frames != 1 || columns % grid || rows % grid) {
      throw Error("it is a Siemens MOSAIC of " + std::to_string(std::llround(*n)) +
                      " images in a " + std::to_string(columns) + "x" + std::to_string(rows) + "x" +
                      std::to_string(frames) + " image, which is no grid of " +
                      std::to_string(grid) + "x" + std::to_string(grid) + " tiles",
                  fileAt(file));
    }
    slicesInFile = static_cast<int>(*n);
    tileColumns = columns / grid;
    tileRows = rows / grid;
    const auto nx = detail::csaNumber(csa, "SliceNormalVector", 0);
    const auto ny = detail::csaNumber(csa, "SliceNormalVector", 1);
    const auto nz = detail::csaNumber(csa, "SliceNormalVector", 2);
    if (nx && ny && nz && glm::length(glm::dvec3(*nx, *ny, *nz)) > 0.5) {
      sliceNormal = glm::normalize(glm::dvec3(*nx, *ny, *nz));
    }
    mosaic = true;
  }
  const double sliceGap = sliceSpacingOf(ds, file);

  out.columns = tileColumns;
  out.rows = tileRows;
  out.type = type;
  out.components = components;
  out.planar = planar;
  out.syntax = g.syntax;
  out.photometric = photometric;
  out.lossy = g.lossy != 0;
  if (mosaic) {
    out.notes.push_back("Siemens mosaic: " + std::to_string(slicesInFile) + " tiles of " +
                        std::to_string(tileColumns) + "x" + std::to_string(tileRows) + " in a " +
                        std::to_string(grid) + "x" + std::to_string(grid) + " grid");
  }

  const std::size_t pixelBytes = sample * static_cast<std::size_t>(components);
  const std::size_t tileBytes =
      pixelBytes * static_cast<std::size_t>(tileColumns) * static_cast<std::size_t>(tileRows);
  for (int k = 0; k < slicesInFile; ++k) {
    Slice s;
    s.file = file;
    s.index = k;
    s.plane = base;
    if (enhanced) readFunctionalGroups(ds, static_cast<std::size_t>(k), s.plane, file);
    if (mosaic) {
      const glm::dvec2 d = s.plane.pixelSpacing.value_or(glm::dvec2(1.0));
      if (s.plane.position) {
        s.plane.position = *s.plane.position + s.plane.row * (0.5 * (columns - tileColumns) * d.x) +
                           s.plane.column * (0.5 * (rows - tileRows) * d.y) +
                           sliceNormal * (k * sliceGap);
      }
      s.pixels.resize(tileBytes);
      const std::size_t tileRow = static_cast<std::size_t>(tileColumns) * pixelBytes;
      const std::size_t sheetRow = static_cast<std::size_t>(columns) * pixelBytes;
      const std::size_t x0 = static_cast<std::size_t>(k % grid * tileColumns) * pixelBytes;
      const std::size_t y0 = static_cast<std::size_t>(k / grid * tileRows);
      for (int j = 0; j < tileRows; ++j) {
        std::copy_n(buffer.data() + (y0 + static_cast<std::size_t>(j)) * sheetRow + x0, tileRow,
                    s.pixels.data() + static_cast<std::size_t>(j) * tileRow);
      }
    } else {
      if (!enhanced && frames > 1 && s.plane.position) {
        // A legacy multi-frame image: one position, frames a slice spacing apart.
        if (!(sliceGap > 0)) {
          throw Error("it holds " + std::to_string(frames) +
                          " frames but neither per-frame positions nor a slice spacing",
                      fileAt(file));
        }
        s.plane.position =
            *s.plane.position + glm::cross(s.plane.row, s.plane.column) * (k * sliceGap);
      }
      // A frame's bytes as decoded (planar colour stays planar: the conversion reads it so).
      const auto from = buffer.begin() + static_cast<std::ptrdiff_t>(std::size_t(k) * tileBytes);
      s.pixels.assign(from, from + static_cast<std::ptrdiff_t>(tileBytes));
    }
    out.heldBytes += s.pixels.size();
    out.slices.push_back(std::move(s));
  }
}

std::string pack(const Decoded& d) {
  Packer p;
  for (std::int64_t v :
       {std::int64_t{d.columns}, std::int64_t{d.rows}, static_cast<std::int64_t>(d.type),
        std::int64_t{d.components}, std::int64_t{d.planar}, std::int64_t{d.lossy}}) {
    p.i64(v);
  }
  p.str(d.syntax);
  p.str(d.photometric);
  p.i64(static_cast<std::int64_t>(d.notes.size()));
  for (const std::string& n : d.notes) p.str(n);
  p.i64(static_cast<std::int64_t>(d.slices.size()));
  for (const Slice& s : d.slices) {
    const Plane& q = s.plane;
    p.i64(s.index);
    p.i64(q.position.has_value());
    const glm::dvec3 at = q.position.value_or(glm::dvec3(0.0));
    const glm::dvec2 ps = q.pixelSpacing.value_or(glm::dvec2(0.0));
    for (double v : {at.x, at.y, at.z, q.row.x, q.row.y, q.row.z, q.column.x, q.column.y,
                     q.column.z, ps.x, ps.y, q.scaling.slope, q.scaling.intercept}) {
      p.f64(v);
    }
    p.i64(q.oriented);
    p.i64(q.pixelSpacing.has_value());
    p.bytes(s.pixels);
  }
  return p.take();
}

Decoded unpack(std::string packed, const fs::path& file) {
  Unpacker u(std::move(packed));
  Decoded d;
  d.columns = static_cast<int>(u.i64());
  d.rows = static_cast<int>(u.i64());
  d.type = static_cast<io::StoredType>(u.i64());
  d.components = static_cast<int>(u.i64());
  d.planar = u.i64() != 0;
  d.lossy = u.i64() != 0;
  d.syntax = u.str();
  d.photometric = u.str();
  for (std::int64_t n = u.i64(); n > 0; --n) d.notes.push_back(u.str());
  for (std::int64_t n = u.i64(); n > 0; --n) {
    Slice s;
    s.file = file;
    s.index = static_cast<int>(u.i64());
    const bool hasPosition = u.i64() != 0;
    double v[13];
    for (double& x : v) x = u.f64();
    if (hasPosition) s.plane.position = glm::dvec3(v[0], v[1], v[2]);
    s.plane.row = {v[3], v[4], v[5]};
    s.plane.column = {v[6], v[7], v[8]};
    s.plane.scaling.slope = v[11];
    s.plane.scaling.intercept = v[12];
    s.plane.oriented = u.i64() != 0;
    if (u.i64() != 0) s.plane.pixelSpacing = glm::dvec2(v[9], v[10]);
    s.pixels = u.bytes();
    d.slices.push_back(std::move(s));
  }
  return d;
}

// Adds the slices of `file` to `out` (the first file of a series describes them all).
void decodeFile(const fs::path& file, Decoded& out, bool first) {
  checkDicomStructure(file);
  Decoded one = unpack(runIsolated(file,
                                   [&] {
                                     Decoded d;
                                     d.heldBytes = out.heldBytes;
                                     decodeSlices(file, d);
                                     return pack(d);
                                   }),
                       file);
  if (first) {
    out.columns = one.columns;
    out.rows = one.rows;
    out.type = one.type;
    out.components = one.components;
    out.planar = one.planar;
    out.syntax = one.syntax;
    out.photometric = one.photometric;
    out.notes = one.notes;
  } else if (one.columns != out.columns || one.rows != out.rows || one.type != out.type ||
             one.components != out.components || one.planar != out.planar) {
    throw Error("its slices are " + std::to_string(one.columns) + "x" + std::to_string(one.rows) +
                    " " + io::toString(one.type) + " x" + std::to_string(one.components) +
                    " where the series' first file's are " + std::to_string(out.columns) + "x" +
                    std::to_string(out.rows) + " " + io::toString(out.type) + " x" +
                    std::to_string(out.components),
                fileAt(file));
  }
  out.lossy = out.lossy || one.lossy;
  for (Slice& s : one.slices) {
    out.heldBytes += s.pixels.size();
    out.slices.push_back(std::move(s));
  }
}

std::string describeSlice(const Slice& s) {
  return s.file.filename().string() + (s.index ? " (slice " + std::to_string(s.index) + ")" : "");
}

// Orders the slices along their normal and checks that they make one evenly spaced volume;
// returns the slice spacing (0 for one slice).
double stackSlices(std::vector<Slice>& slices, const fs::path& path) {
  const Plane& p0 = slices.front().plane;
  for (const Slice& s : slices) {
    if (glm::length(s.plane.row - p0.row) > 1e-3 ||
        glm::length(s.plane.column - p0.column) > 1e-3) {
      throw Error(describeSlice(s) + "'s orientation differs from " +
                      describeSlice(slices.front()) + "'s: the slices are no one volume",
                  fileAt(path));
    }
    if (s.plane.pixelSpacing.has_value() != p0.pixelSpacing.has_value() ||
        (p0.pixelSpacing && glm::length(*s.plane.pixelSpacing - *p0.pixelSpacing) > 1e-4)) {
      throw Error(
          describeSlice(s) + "'s PixelSpacing differs from " + describeSlice(slices.front()) + "'s",
          fileAt(path));
    }
    if (s.plane.position.has_value() != p0.position.has_value()) {
      throw Error(describeSlice(s) + " has " + (s.plane.position ? "an" : "no") +
                      " ImagePositionPatient where " + describeSlice(slices.front()) + " has " +
                      (p0.position ? "one" : "none"),
                  fileAt(path));
    }
  }
  if (slices.size() == 1) return 0.0;
  if (!p0.position) {
    throw Error(std::to_string(slices.size()) +
                    " slices without ImagePositionPatient: their order and spacing are unknown",
                fileAt(path));
  }
  const glm::dvec3 normal = glm::cross(p0.row, p0.column);
  auto along = [&](const Slice& s) { return glm::dot(*s.plane.position, normal); };
  std::stable_sort(slices.begin(), slices.end(),
                   [&](const Slice& a, const Slice& b) { return along(a) < along(b); });
  // Repeated positions: several volumes (a time series, repeated acquisitions, mosaics of
  // one protocol) in one series.
  std::map<long long, int> atPosition;
  for (const Slice& s : slices) ++atPosition[std::llround(along(s) * 1000.0)];
  int repeats = 0;
  for (const auto& [at, n] : atPosition) repeats = std::max(repeats, n);
  if (repeats > 1) {
    std::string files;
    int listed = 0;
    std::vector<fs::path> seen;
    for (const Slice& s : slices) {
      if (std::find(seen.begin(), seen.end(), s.file) != seen.end()) continue;
      seen.push_back(s.file);
      if (listed++ < 4) files += (files.empty() ? "" : ", ") + s.file.filename().string();
    }
    if (seen.size() > 4) files += ", ...";
    throw Error("the series holds " + std::to_string(repeats) +
                    " volumes at the same slice positions (a time series or repeated "
                    "acquisitions; files " +
                    files +
                    "): read one of its files as the volume, or the files as frames with "
                    "VolumeSequenceSource ('files' a pattern such as 'run/f_%03d.dcm')",
                fileAt(path));
  }
  std::vector<double> gaps;
  for (std::size_t k = 1; k < slices.size(); ++k) {
    gaps.push_back(along(slices[k]) - along(slices[k - 1]));
  }
  const double spacing = *std::min_element(gaps.begin(), gaps.end());
  for (std::size_t k = 1; k < slices.size(); ++k) {
    if (gaps[k - 1] > 1.01 * spacing) {
      throw Error("the slices are not evenly spaced (" + std::to_string(gaps[k - 1]) +
                      " mm before " + describeSlice(slices[k]) + ", " + std::to_string(spacing) +
                      " mm elsewhere): missing slices?",
                  fileAt(path));
    }
    // Slices off the normal line (a tilted gantry) would be sheared: voxflow's grid is not.
    const glm::dvec3 offset = *slices[k].plane.position - *slices[k - 1].plane.position;
    if (glm::length(offset - normal * gaps[k - 1]) > 0.01 * spacing + 1e-6) {
      throw Error(
          "the slices are offset within their plane from one to the next (a tilted "
          "gantry or a sheared series, before " +
              describeSlice(slices[k]) + "): voxflow's voxel grid cannot hold it",
          fileAt(path));
    }
  }
  return spacing;
}

std::shared_ptr<Volume> assemble(Decoded& d, const fs::path& path, const io::ReadOptions& options) {
  std::vector<Slice>& slices = d.slices;
  double spacingZ = stackSlices(slices, path);
  const Plane& p0 = slices.front().plane;
  const glm::dvec2 inPlane = p0.pixelSpacing.value_or(glm::dvec2(1.0));
  if (spacingZ == 0.0) spacingZ = 1.0;
  const std::size_t perSlice =
      static_cast<std::size_t>(d.columns) * static_cast<std::size_t>(d.rows);
  const std::size_t count = perSlice * slices.size();
  const std::size_t sliceBytes =
      perSlice * static_cast<std::size_t>(d.components) * io::storedBytes(d.type);
  std::vector<std::byte> stacked;
  stacked.reserve(sliceBytes * slices.size());
  bool oneScaling = true;
  for (const Slice& s : slices) {
    oneScaling = oneScaling && s.plane.scaling.slope == p0.scaling.slope &&
                 s.plane.scaling.intercept == p0.scaling.intercept;
  }
  io::ConvertedVoxels voxels{VoxelFormat::F32, {}, {}};
  auto convert = [&](const std::byte* src, std::size_t n, io::Scaling scaling) {
    if (d.components == 1) return io::convertVoxels(src, n, d.type, false, scaling, path);
    const std::size_t voxelStride = d.planar ? 1 : static_cast<std::size_t>(d.components);
    const std::size_t componentStride = d.planar ? n : 1;
    return io::convertComponent(src, n, d.components, voxelStride, componentStride, d.type, false,
                                scaling, options.component, path);
  };
  if (oneScaling && !d.planar) {
    for (const Slice& s : slices) stacked.insert(stacked.end(), s.pixels.begin(), s.pixels.end());
    voxels = convert(stacked.data(), count, p0.scaling);
  } else {
    // Per-slice scaling (all f32 then) or planar colour: each slice converted on its own.
    for (const Slice& s : slices) {
      io::Scaling scaling = s.plane.scaling;
      scaling.toFloat = !oneScaling;
      io::ConvertedVoxels c = convert(s.pixels.data(), perSlice, scaling);
      voxels.format = c.format;
      voxels.bytes.insert(voxels.bytes.end(), c.bytes.begin(), c.bytes.end());
      voxels.colour.insert(voxels.colour.end(), c.colour.begin(), c.colour.end());
    }
  }
  auto volume = io::makeVolume(glm::ivec3(d.columns, d.rows, static_cast<int>(slices.size())),
                               std::move(voxels));
  volume->setSpacing({inPlane.x, inPlane.y, spacingZ});
  const glm::dvec3 normal = glm::cross(p0.row, p0.column);
  glm::dmat4 model(1.0);
  model[0] = glm::dvec4(p0.row, 0.0);
  model[1] = glm::dvec4(p0.column, 0.0);
  model[2] = glm::dvec4(normal, 0.0);
  // ImagePositionPatient is the centre of the first voxel; the model places voxel corners.
  const glm::dvec3 first = p0.position.value_or(glm::dvec3(0.0));
  model[3] = glm::dvec4(
      first - 0.5 * (p0.row * inPlane.x + p0.column * inPlane.y + normal * spacingZ), 1.0);
  volume->setModelMatrix(model);

  SourceDescription& source = volume->mutableSource();
  source.format = "DICOM";
  source.reader = std::string("GDCM ") + gdcm::Version::GetVersion() +
                  " (parsing, pixel decoding), slices placed by voxflow";
  source.storedType = io::toString(d.type);
  source.components = d.components;
  source.frame = AnatomicalFrame::LPS;
  source.notes = d.notes;
  if (d.components > 1) source.notes.push_back(options.component.describe(d.components));
  if (slices.size() > 1) source.notes.push_back(std::to_string(slices.size()) + " slices");
  source.notes.push_back("transfer syntax " + d.syntax + (d.lossy ? " (lossy)" : ""));
  if (!p0.position) source.notes.push_back("no ImagePositionPatient: placed at the origin");
  if (!p0.oriented) source.notes.push_back("no ImageOrientationPatient: axis-aligned");
  if (!p0.pixelSpacing) source.notes.push_back("no PixelSpacing: 1 mm assumed");
  if (d.photometric == "MONOCHROME1") {
    source.notes.push_back("MONOCHROME1: high values display dark; the values are kept");
  }
  if (!p0.scaling.identity() && oneScaling) {
    source.notes.push_back("rescaled by slope " + std::to_string(p0.scaling.slope) +
                           ", intercept " + std::to_string(p0.scaling.intercept));
  } else if (!oneScaling) {
    source.notes.push_back("rescaled slice by slice (slopes and intercepts differ)");
  }
  volume->computeRanges();
  return volume;
}

}  // namespace

std::string SeriesSummary::label() const {
  std::string s =
      (uid.empty() ? "(no SeriesInstanceUID)" : uid) + " (#" + (number.empty() ? "?" : number);
  if (!description.empty()) s += " '" + description + "'";
  if (!modality.empty()) s += ", " + modality;
  s += ", " + std::to_string(files) + (files == 1 ? " file" : " files");
  if (columns > 0 && rows > 0) s += ", " + std::to_string(columns) + "x" + std::to_string(rows);
  return s + ")";
}

std::vector<SeriesSummary> listSeries(const fs::path& path) {
  std::vector<SeriesSummary> out;
  for (const Series& s : groupSeries(path)) out.push_back(s.summary);
  return out;
}

std::shared_ptr<Volume> readDicomVolume(const fs::path& path, const io::ReadOptions& options) {
  const std::vector<Series> series = groupSeries(path);
  const Series& chosen = chooseSeries(series, options.series, path);
  Decoded decoded;
  for (std::size_t k = 0; k < chosen.files.size(); ++k) {
    decodeFile(chosen.files[k], decoded, k == 0);
  }
  // The stacked copy and the converted voxels (at most f32 per voxel).
  requireMemory(checkedSum(decoded.heldBytes,
                           checkedProduct({decoded.columns, decoded.rows,
                                           static_cast<std::int64_t>(decoded.slices.size()), 4},
                                          path.string()),
                           path.string()),
                "the DICOM series '" + path.string() + "'");
  std::shared_ptr<Volume> volume = assemble(decoded, path, options);
  if (series.size() > 1) {
    volume->mutableSource().notes.push_back("series " + chosen.summary.label() + " of " +
                                            std::to_string(series.size()) + " in the folder");
  }
  return volume;
}

void registerReaders() {
  io::registerVolumeReader(
      {"DICOM (GDCM)",
       [](const fs::path& f) { return io::isDicomFile(f) || io::isDicomSeriesFolder(f); },
       readDicomVolume});
}

}  // namespace voxflow::dicom

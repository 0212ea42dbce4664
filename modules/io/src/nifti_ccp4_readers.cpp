// NIfTI-1/2 and CCP4/MRC readers (issue 8). Both are binary headers with fixed offsets; every
// field used is read through one accessor that knows the file's byte order, and every error
// names the file.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include <glm/gtc/quaternion.hpp>

#include "byte_source.hpp"
#include "reader_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/region_reading.hpp"
#include "voxflow/io/stored_voxels.hpp"
#include "voxflow/io/volume_readers.hpp"
#include "voxflow/io/world_frame.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;

using detail::ByteSource;
using detail::fileAt;

namespace {

// Reads little- or big-endian fields at byte offsets, with bounds checks.
class Fields {
 public:
  Fields(const std::vector<std::byte>& b, bool swap, const fs::path& file)
      : b_(b), swap_(swap), file_(file) {}
  template <class T>
  T get(std::size_t offset) const {
    if (offset + sizeof(T) > b_.size()) throw Error("the header is truncated", fileAt(file_));
    std::byte tmp[sizeof(T)];
    std::memcpy(tmp, b_.data() + offset, sizeof(T));
    if (swap_) std::reverse(tmp, tmp + sizeof(T));
    T v;
    std::memcpy(&v, tmp, sizeof(T));
    return v;
  }

 private:
  const std::vector<std::byte>& b_;
  bool swap_;
  const fs::path& file_;
};

// NIfTI's datatype codes (nifti1.h) for the types voxflow reads.
bool niftiStoredType(int code, StoredType& type) {
  switch (code) {
    case 2:
      type = StoredType::U8;
      return true;
    case 4:
      type = StoredType::I16;
      return true;
    case 8:
      type = StoredType::I32;
      return true;
    case 16:
      type = StoredType::F32;
      return true;
    case 64:
      type = StoredType::F64;
      return true;
    case 256:
      type = StoredType::I8;
      return true;
    case 512:
      type = StoredType::U16;
      return true;
    case 768:
      type = StoredType::U32;
      return true;
    case 1024:
      type = StoredType::I64;
      return true;
    case 1280:
      type = StoredType::U64;
      return true;
    default:
      return false;
  }
}

// ---- NIfTI --------------------------------------------------------------------------------

struct NiftiHeader {
  std::int64_t dims[8] = {};
  double pixdim[8] = {};
  int typeCode = 0;
  StoredType type = StoredType::U8;
  int interleaved = 1;  // RGB24 (3) and RGBA32 (4): u8 components stored together per voxel
  std::int64_t voxOffset = 0;
  double slope = 0.0, inter = 0.0;
  int qformCode = 0, sformCode = 0;
  double quatern[3] = {}, qoffset[3] = {};
  double srow[3][4] = {};
  bool swap = false;
  bool pair = false;  // a .hdr/.img pair ("ni1"): the voxels are in the .img file
};

NiftiHeader parseNiftiHeader(const std::vector<std::byte>& b, const fs::path& file) {
  if (b.size() < 348)
    throw Error("too small for a NIfTI header (" + std::to_string(b.size()) + " bytes)",
                fileAt(file));
  std::int32_t size;
  std::memcpy(&size, b.data(), 4);
  std::int32_t swapped = size;
  {
    std::byte t[4];
    std::memcpy(t, &size, 4);
    std::reverse(t, t + 4);
    std::memcpy(&swapped, t, 4);
  }
  NiftiHeader h;
  const bool v1 = size == 348 || swapped == 348;
  const bool v2 = size == 540 || swapped == 540;
  if (!v1 && !v2)
    throw Error("not a NIfTI file (header size " + std::to_string(size) + ")", fileAt(file));
  h.swap = (v1 && size != 348) || (v2 && size != 540);
  const Fields f(b, h.swap, file);
  if (v1) {
    const char* m = reinterpret_cast<const char*>(b.data() + 344);
    if (std::memcmp(m, "n+1\0", 4) != 0 && std::memcmp(m, "ni1\0", 4) != 0) {
      throw Error("NIfTI-1 magic is neither 'n+1' nor 'ni1'", fileAt(file));
    }
    h.pair = m[1] == 'i';
    for (int i = 0; i < 8; ++i)
      h.dims[i] = f.get<std::int16_t>(40 + 2 * static_cast<std::size_t>(i));
    h.typeCode = f.get<std::int16_t>(70);
    for (int i = 0; i < 8; ++i) h.pixdim[i] = f.get<float>(76 + 4 * static_cast<std::size_t>(i));
    const float voxOffset = f.get<float>(108);
    if (!(voxOffset >= 0.0f && voxOffset < 9.0e18f)) {
      throw Error("vox_offset " + std::to_string(voxOffset) + " is not a byte offset",
                  fileAt(file));
    }
    h.voxOffset = static_cast<std::int64_t>(voxOffset);
    h.slope = f.get<float>(112);
    h.inter = f.get<float>(116);
    h.qformCode = f.get<std::int16_t>(252);
    h.sformCode = f.get<std::int16_t>(254);
    for (int i = 0; i < 3; ++i) {
      h.quatern[i] = f.get<float>(256 + 4 * static_cast<std::size_t>(i));
      h.qoffset[i] = f.get<float>(268 + 4 * static_cast<std::size_t>(i));
      for (int j = 0; j < 4; ++j)
        h.srow[i][j] =
            f.get<float>(280 + 16 * static_cast<std::size_t>(i) + 4 * static_cast<std::size_t>(j));
    }
  } else {
    if (b.size() < 540) throw Error("too small for a NIfTI-2 header", fileAt(file));
    const char* m = reinterpret_cast<const char*>(b.data() + 4);
    if (std::memcmp(m, "n+2\0", 4) != 0) throw Error("NIfTI-2 magic is not 'n+2'", fileAt(file));
    h.typeCode = f.get<std::int16_t>(12);
    for (int i = 0; i < 8; ++i)
      h.dims[i] = f.get<std::int64_t>(16 + 8 * static_cast<std::size_t>(i));
    for (int i = 0; i < 8; ++i) h.pixdim[i] = f.get<double>(104 + 8 * static_cast<std::size_t>(i));
    h.voxOffset = f.get<std::int64_t>(168);
    h.slope = f.get<double>(176);
    h.inter = f.get<double>(184);
    h.qformCode = f.get<std::int32_t>(344);
    h.sformCode = f.get<std::int32_t>(348);
    for (int i = 0; i < 3; ++i) {
      h.quatern[i] = f.get<double>(352 + 8 * static_cast<std::size_t>(i));
      h.qoffset[i] = f.get<double>(376 + 8 * static_cast<std::size_t>(i));
      for (int j = 0; j < 4; ++j)
        h.srow[i][j] =
            f.get<double>(400 + 32 * static_cast<std::size_t>(i) + 8 * static_cast<std::size_t>(j));
    }
  }
  if (h.dims[0] < 1 || h.dims[0] > 7)
    throw Error("dim[0] = " + std::to_string(h.dims[0]) + " is not 1 to 7", fileAt(file));
  for (int i = 1; i <= 7; ++i) {
    if (i > h.dims[0]) h.dims[i] = 1;
    if (h.dims[i] < 1)
      throw Error(
          "dim[" + std::to_string(i) + "] = " + std::to_string(h.dims[i]) + " is not positive",
          fileAt(file));
  }
  for (int i = 6; i <= 7; ++i) {
    if (h.dims[i] != 1)
      throw Error("6D and 7D NIfTI data is not supported (dim[" + std::to_string(i) +
                      "] = " + std::to_string(h.dims[i]) + ")",
                  fileAt(file));
  }
  if (h.typeCode == 128 || h.typeCode == 2304) {
    h.type = StoredType::U8;
    h.interleaved = h.typeCode == 128 ? 3 : 4;
    if (h.dims[5] != 1) {
      throw Error("an RGB NIfTI file with dim[5] = " + std::to_string(h.dims[5]) +
                      " (vectors of colours) is not supported",
                  fileAt(file));
    }
  } else if (!niftiStoredType(h.typeCode, h.type)) {
    throw Error("NIfTI datatype " + std::to_string(h.typeCode) +
                    " is not supported (supported: uint8, int8, int16, uint16, int32, uint32, "
                    "int64, uint64, float32, float64, RGB24, RGBA32; complex types are not)",
                fileAt(file));
  }
  if (!h.pair && h.voxOffset < (v1 ? 348 : 540))
    throw Error("vox_offset " + std::to_string(h.voxOffset) + " lies inside the header",
                fileAt(file));
  return h;
}

// Voxel (i, j, k) to world (mm): the sform, else the qform, else the spacings.
glm::dmat4 niftiIndexToWorld(const NiftiHeader& h) {
  glm::dmat4 m(1.0);
  if (h.sformCode > 0) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m[c][r] = h.srow[r][c];
    return m;
  }
  const glm::dvec3 spacing(std::abs(h.pixdim[1]), std::abs(h.pixdim[2]), std::abs(h.pixdim[3]));
  if (h.qformCode > 0) {
    const double b = h.quatern[0], c = h.quatern[1], d = h.quatern[2];
    const double a = std::sqrt(std::max(0.0, 1.0 - (b * b + c * c + d * d)));
    const glm::dmat3 r = glm::mat3_cast(glm::dquat(a, b, c, d));
    const double qfac = h.pixdim[0] < 0.0 ? -1.0 : 1.0;
    for (int col = 0; col < 3; ++col) {
      m[col] = glm::dvec4(r[col] * spacing[col] * (col == 2 ? qfac : 1.0), 0.0);
    }
    m[3] = glm::dvec4(h.qoffset[0], h.qoffset[1], h.qoffset[2], 1.0);
    return m;
  }
  for (int col = 0; col < 3; ++col) m[col][col] = spacing[col] > 0.0 ? spacing[col] : 1.0;
  return m;
}

struct NiftiFile {
  NiftiHeader header;
  std::vector<std::byte> bytes;  // the (decompressed) data file, up to the end of the voxels
  fs::path dataFile;             // the file itself, or the .img of a .hdr/.img pair
  bool located = false;  // plain data left in dataFile (loadNifti's locateOnly): no bytes read
};

// The header and image files of a NIfTI-1 pair given by either name (.hdr/.img, gzipped or not).
struct PairFiles {
  fs::path header, image;
};
PairFiles pairFiles(const fs::path& file) {
  std::string name = file.string();
  const std::string l = detail::lower(name);
  const bool gz = l.size() > 3 && l.compare(l.size() - 3, 3, ".gz") == 0;
  const std::size_t stem = name.size() - (gz ? 7 : 4);
  const std::string tail = gz ? name.substr(name.size() - 3) : "";
  const bool upper = name[stem + 1] == 'H' || name[stem + 1] == 'I';
  return {name.substr(0, stem) + (upper ? ".HDR" : ".hdr") + tail,
          name.substr(0, stem) + (upper ? ".IMG" : ".img") + tail};
}

bool isPairName(const fs::path& file) {
  for (const char* e : {".hdr", ".img", ".hdr.gz", ".img.gz"}) {
    if (detail::hasSuffix(file, e)) return true;
  }
  return false;
}

std::string voxelsText(const NiftiHeader& h) {
  return std::to_string(h.dims[1]) + " x " + std::to_string(h.dims[2]) + " x " +
         std::to_string(h.dims[3]) + " x " + std::to_string(h.dims[4]) + " voxels";
}

// Reads exactly the `need` bytes the header describes from `source` into `bytes` (which may
// hold its first bytes already): a gzip bomb or a FIFO cannot make us read or allocate more.
void readDescribedBytes(ByteSource& source, std::vector<std::byte>& bytes, std::uint64_t need,
                        const NiftiHeader& h, const fs::path& file) {
  auto tooShort = [&](std::uint64_t holds) {
    return Error("holds " + std::to_string(holds) + " bytes, the header needs " +
                     std::to_string(need) + " (" + voxelsText(h) + ")",
                 fileAt(file));
  };
  if (source.knownSize() && *source.knownSize() < need) throw tooShort(*source.knownSize());
  requireMemory(need, "'" + file.string() + "' (" + voxelsText(h) + ")");
  if (bytes.size() > need) {
    bytes.resize(static_cast<std::size_t>(need));
  } else {
    source.read(bytes, need - bytes.size());
  }
  if (bytes.size() < need) throw tooShort(source.consumed());
  if (!source.knownSize() && source.consumed() > need) {
    throw Error("holds more data than the header says (" + std::to_string(need) + " bytes)",
                fileAt(file));
  }
  source.expectEnd(need);
}

// `locateOnly`: where the data is plain in a regular file, check its size and leave it there.
// Whether the data of `source` is plain in a regular file of at least `need` bytes (an error
// when it is plain but too short).
bool locate(const ByteSource& source, std::uint64_t need, const NiftiHeader& h,
            const fs::path& file) {
  if (source.compressed() || !source.knownSize()) return false;
  if (*source.knownSize() < need) {
    throw Error("holds " + std::to_string(*source.knownSize()) + " bytes, the header needs " +
                    std::to_string(need) + " (" + voxelsText(h) + ")",
                fileAt(file));
  }
  return true;
}

NiftiFile loadNifti(const fs::path& file, bool locateOnly = false) {
  // Header first (540 bytes covers NIfTI-2; a small NIfTI-1 file may hold fewer), then exactly
  // the bytes it says.
  const bool pairName = isPairName(file);
  const PairFiles pair = pairName ? pairFiles(file) : PairFiles{file, file};
  NiftiFile n;
  ByteSource headerSource(pair.header);
  headerSource.read(n.bytes, 540);
  n.header = parseNiftiHeader(n.bytes, pair.header);
  const NiftiHeader& h = n.header;
  if (h.pair != pairName) {
    throw Error(h.pair ? "the header says its voxels are in a separate .img file ('ni1'): name "
                         "the .hdr or .img of the pair"
                       : "a single-file NIfTI ('n+1') must be named .nii or .nii.gz",
                fileAt(file));
  }
  const std::string what = file.string() + ": the header's data size";
  checkedVoxelCount(glm::i64vec3(h.dims[1], h.dims[2], h.dims[3]), VoxelFormat::F32, file.string());
  const std::uint64_t dataBytes =
      checkedProduct({h.dims[1], h.dims[2], h.dims[3], h.dims[4], h.dims[5], h.interleaved,
                      static_cast<std::int64_t>(storedBytes(h.type))},
                     what);
  const std::uint64_t need = checkedSum(static_cast<std::uint64_t>(h.voxOffset), dataBytes, what);
  n.dataFile = pair.image;
  if (h.pair) {
    std::error_code ec;
    if (!fs::exists(pair.image, ec)) {
      throw Error("the image file '" + pair.image.filename().string() + "' of this pair is missing",
                  fileAt(pair.header));
    }
    n.bytes.clear();
    ByteSource imageSource(pair.image);
    if (locateOnly && locate(imageSource, need, h, pair.image)) {
      n.located = true;
      return n;
    }
    readDescribedBytes(imageSource, n.bytes, need, h, pair.image);
  } else {
    if (locateOnly && locate(headerSource, need, h, file)) {
      n.located = true;
      return n;
    }
    readDescribedBytes(headerSource, n.bytes, need, h, file);
  }
  return n;
}

// nibabel's rule (Nifti1Header.get_slope_inter): a zero or non-finite scl_slope means the data
// is not scaled; a valid slope with a non-finite intercept is an error.
Scaling niftiScaling(const NiftiHeader& h, const fs::path& file, std::vector<std::string>& notes) {
  if (h.slope == 0.0 || !std::isfinite(h.slope)) {
    if (h.slope != 0.0)
      notes.push_back("scl_slope is " + std::to_string(h.slope) +
                      ": read unscaled, as nibabel does");
    return {};
  }
  if (!std::isfinite(h.inter)) {
    throw Error("scl_slope is " + std::to_string(h.slope) + " but scl_inter is " +
                    std::to_string(h.inter) + ": a valid slope needs a finite intercept",
                fileAt(file));
  }
  if (h.slope != 1.0 || h.inter != 0.0) {
    notes.push_back("scaled by scl_slope " + std::to_string(h.slope) + ", scl_inter " +
                    std::to_string(h.inter));
  }
  return {h.slope, h.inter};
}

std::shared_ptr<Volume> niftiFrame(const NiftiFile& n, int frame, const fs::path& file,
                                   const ComponentChoice& choice) {
  const NiftiHeader& h = n.header;
  if (frame < 0 || frame >= h.dims[4]) {
    throw Error("frame " + std::to_string(frame) + " of " + std::to_string(h.dims[4]),
                fileAt(file));
  }
  SourceDescription source;
  source.format = "NIfTI-1/2";
  source.reader = "voxflow";
  source.storedType = h.interleaved == 3   ? "RGB24"
                      : h.interleaved == 4 ? "RGBA32"
                                           : toString(h.type);
  source.frame = AnatomicalFrame::RAS;
  source.frames = static_cast<int>(h.dims[4]);
  const glm::i64vec3 dims(h.dims[1], h.dims[2], h.dims[3]);
  const std::size_t count = checkedVoxelCount(dims, VoxelFormat::F32, file.string());
  // Components (dim[5], a vector intent) are the slowest axis: planes of x y z t each.
  // RGB24/RGBA32 hold their components together per voxel.
  const int components = h.interleaved > 1 ? h.interleaved : static_cast<int>(h.dims[5]);
  source.components = components;
  const std::size_t voxelStride = static_cast<std::size_t>(h.interleaved);
  const std::size_t componentStride =
      h.interleaved > 1 ? 1 : count * static_cast<std::size_t>(h.dims[4]);
  const Scaling scaling = niftiScaling(h, file, source.notes);
  if (components > 1) source.notes.push_back(choice.describe(components));
  std::shared_ptr<Volume> volume;
  if (n.located) {
    const std::uint64_t at =
        static_cast<std::uint64_t>(h.voxOffset) +
        static_cast<std::uint64_t>(frame) * count * voxelStride * storedBytes(h.type);
    volume = Volume::readOnDemand(
        glm::ivec3(dims), convertedFormat(h.type, scaling),
        plainVoxelRegions(n.dataFile, file, at, glm::ivec3(dims), h.type, h.swap, scaling));
  } else {
    const std::byte* src =
        n.bytes.data() + h.voxOffset +
        static_cast<std::size_t>(frame) * count * voxelStride * storedBytes(h.type);
    ConvertedVoxels c = convertComponent(src, count, components, voxelStride, componentStride,
                                         h.type, h.swap, scaling, choice, file);
    volume = makeVolume(glm::ivec3(dims), std::move(c));
  }
  placeVoxelCentres(*volume, niftiIndexToWorld(h), fileAt(file));
  volume->mutableSource() = std::move(source);
  if (!n.located) volume->computeRanges();
  return volume;
}

}  // namespace

bool isNiftiFile(const fs::path& file) {
  return detail::hasSuffix(file, ".nii") || detail::hasSuffix(file, ".nii.gz") || isPairName(file);
}

std::shared_ptr<Volume> readNiftiVolume(const fs::path& file, int frame,
                                        const ReadOptions& options) {
  if (options.onDemand) {
    NiftiFile located = loadNifti(file, true);
    const NiftiHeader& h = located.header;
    const bool oneComponent = h.interleaved <= 1 && h.dims[5] <= 1;
    if (located.located && oneComponent) return niftiFrame(located, frame, file, options.component);
  }
  return niftiFrame(loadNifti(file), frame, file, options.component);
}

int niftiFrameCount(const fs::path& file) {
  return static_cast<int>(loadNifti(file).header.dims[4]);
}

NiftiSequence::NiftiSequence(const fs::path& file) : file_(file) {
  auto n = std::make_shared<NiftiFile>(loadNifti(file, true));
  const bool oneComponent = n->header.interleaved <= 1 && n->header.dims[5] <= 1;
  if (!n->located || !oneComponent) n = std::make_shared<NiftiFile>(loadNifti(file));
  frames_ = static_cast<int>(n->header.dims[4]);
  data_ = std::move(n);
}

std::shared_ptr<Volume> NiftiSequence::frame(int f, const ComponentChoice& component,
                                             bool onDemand) const {
  const auto& n = *std::static_pointer_cast<const NiftiFile>(data_);
  auto volume = niftiFrame(n, f, file_, component);
  if (n.located && !onDemand) {
    // The frame's own bytes, read now, and its ranges, as a whole read finds them.
    volume->makeResident(glm::ivec3(0), volume->dimensions());
    volume->computeRanges();
  }
  toVoxflowWorld(*volume);
  return volume;
}

// ---- CCP4 / MRC ---------------------------------------------------------------------------

bool isCcp4File(const fs::path& file) {
  return detail::hasSuffix(file, ".ccp4") || detail::hasSuffix(file, ".map") ||
         detail::hasSuffix(file, ".mrc");
}

std::shared_ptr<Volume> readCcp4Volume(const fs::path& file) {
  ByteSource source(file);
  std::vector<std::byte> b;
  source.read(b, 1024);
  if (b.size() < 1024)
    throw Error("too small for a CCP4/MRC header (" + std::to_string(b.size()) + " bytes)",
                fileAt(file));
  // Byte order: the machine stamp (word 53), else whether the mode word is plausible.
  const auto stamp = std::to_integer<unsigned>(b[212]);
  bool swap = false;
  if (stamp == 0x11) {
    swap = true;  // big-endian file
  } else if (stamp != 0x44 && stamp != 0x4) {
    std::int32_t mode;
    std::memcpy(&mode, b.data() + 12, 4);
    swap = mode < 0 || mode > 16;
  }
  if constexpr (std::endian::native == std::endian::big) swap = !swap;
  const Fields f(b, swap, file);
  if (std::memcmp(b.data() + 208, "MAP ", 4) != 0) {
    throw Error("not a CCP4/MRC map (no 'MAP ' at byte 208)", fileAt(file));
  }
  const glm::ivec3 n(f.get<std::int32_t>(0), f.get<std::int32_t>(4), f.get<std::int32_t>(8));
  const int mode = f.get<std::int32_t>(12);
  const glm::ivec3 start(f.get<std::int32_t>(16), f.get<std::int32_t>(20), f.get<std::int32_t>(24));
  const glm::ivec3 sampling(f.get<std::int32_t>(28), f.get<std::int32_t>(32),
                            f.get<std::int32_t>(36));
  const glm::dvec3 cell(f.get<float>(40), f.get<float>(44), f.get<float>(48));
  const glm::dvec3 angles(f.get<float>(52), f.get<float>(56), f.get<float>(60));
  const glm::ivec3 axes(f.get<std::int32_t>(64), f.get<std::int32_t>(68), f.get<std::int32_t>(72));
  const std::int32_t symBytes = f.get<std::int32_t>(92);
  // MRC2000/2014 ORIGIN (words 50-52, Angstrom): where ChimeraX and mrcfile place the first
  // voxel when it is set; the start indices otherwise.
  const glm::dvec3 originField(f.get<float>(196), f.get<float>(200), f.get<float>(204));
  if (glm::any(glm::lessThan(n, glm::ivec3(1)))) {
    throw Error("NC, NR, NS must be positive, got " + std::to_string(n.x) + ", " +
                    std::to_string(n.y) + ", " + std::to_string(n.z),
                fileAt(file));
  }
  glm::ivec3 sorted = axes;
  std::sort(&sorted.x, &sorted.x + 3);
  if (sorted != glm::ivec3(1, 2, 3)) {
    throw Error("MAPC, MAPR, MAPS must be a permutation of 1, 2, 3, got " + std::to_string(axes.x) +
                    ", " + std::to_string(axes.y) + ", " + std::to_string(axes.z),
                fileAt(file));
  }
  StoredType type = StoredType::U8;
  switch (mode) {
    case 0:
      type = StoredType::I8;
      break;
    case 1:
      type = StoredType::I16;
      break;
    case 2:
      type = StoredType::F32;
      break;
    case 6:
      type = StoredType::U16;
      break;
    default:
      throw Error("CCP4/MRC mode " + std::to_string(mode) +
                      " is not supported (supported: 0 int8, 1 int16, 2 float32, 6 uint16)",
                  fileAt(file));
  }
  if (symBytes < 0) throw Error("negative extended header size", fileAt(file));
  const std::string what = file.string() + ": the header's data size";
  const std::size_t count = checkedVoxelCount(glm::i64vec3(n), VoxelFormat::F32, file.string());
  const std::uint64_t offset = 1024 + static_cast<std::uint64_t>(symBytes);
  const std::uint64_t need = checkedSum(
      offset, checkedProduct({n.x, n.y, n.z, static_cast<std::int64_t>(storedBytes(type))}, what),
      what);
  auto tooShort = [&](std::uint64_t holds) {
    return Error("holds " + std::to_string(holds) + " bytes, the header needs " +
                     std::to_string(need) + " (" + std::to_string(n.x) + " x " +
                     std::to_string(n.y) + " x " + std::to_string(n.z) + " voxels)",
                 fileAt(file));
  };
  if (source.knownSize() && *source.knownSize() < need) throw tooShort(*source.knownSize());
  requireMemory(need, "'" + file.string() + "' (" + std::to_string(n.x) + " x " +
                          std::to_string(n.y) + " x " + std::to_string(n.z) + " voxels)");
  source.read(b, need - b.size());
  if (b.size() < need) throw tooShort(b.size());
  source.expectEnd(need);
  ConvertedVoxels c = convertVoxels(b.data() + offset, count, type, swap, {}, file);
  std::vector<std::byte>().swap(b);
  // Reorder columns/rows/sections to x fastest, then y, then z.
  glm::ivec3 dims;
  dims[axes.x - 1] = n.x;
  dims[axes.y - 1] = n.y;
  dims[axes.z - 1] = n.z;
  const std::size_t w = bytesPerVoxel(c.format);
  std::vector<std::byte> xyz(c.bytes.size());
  for (int s = 0; s < n.z; ++s)
    for (int r = 0; r < n.y; ++r)
      for (int col = 0; col < n.x; ++col) {
        glm::ivec3 p;
        p[axes.x - 1] = col;
        p[axes.y - 1] = r;
        p[axes.z - 1] = s;
        const std::size_t from = (static_cast<std::size_t>(s) * n.y + r) * n.x + col;
        const std::size_t to = (static_cast<std::size_t>(p.z) * dims.y + p.y) * dims.x + p.x;
        std::memcpy(xyz.data() + to * w, c.bytes.data() + from * w, w);
      }
  auto volume = std::make_shared<Volume>(dims, c.format, std::move(xyz));
  // Spacing: cell edge / sampling (Angstrom); axes: the unit cell's (triclinic in general).
  glm::dvec3 spacing;
  for (int i = 0; i < 3; ++i) {
    const int m = sampling[i] > 0 ? sampling[i] : dims[i];
    spacing[i] = cell[i] > 0.0 ? cell[i] / m : 1.0;
  }
  volume->setSpacing(spacing);
  const glm::dvec3 rad = glm::radians(angles.x > 0.0 ? angles : glm::dvec3(90.0));
  const glm::dvec3 ax(1.0, 0.0, 0.0);
  const glm::dvec3 bx(std::cos(rad.z), std::sin(rad.z), 0.0);
  const double cx = std::cos(rad.y);
  const double cy = (std::cos(rad.x) - std::cos(rad.y) * std::cos(rad.z)) / std::sin(rad.z);
  const glm::dvec3 cxv(cx, cy, std::sqrt(std::max(0.0, 1.0 - cx * cx - cy * cy)));
  glm::dmat4 model(1.0);
  model[0] = glm::dvec4(ax, 0.0);
  model[1] = glm::dvec4(bx, 0.0);
  model[2] = glm::dvec4(cxv, 0.0);
  glm::dvec3 first;  // the first voxel's grid index along x, y, z
  first[axes.x - 1] = start.x;
  first[axes.y - 1] = start.y;
  first[axes.z - 1] = start.z;
  const bool hasOrigin = originField != glm::dvec3(0.0) && std::isfinite(originField.x) &&
                         std::isfinite(originField.y) && std::isfinite(originField.z);
  const glm::dvec3 corner = hasOrigin ? originField - glm::dmat3(model) * (0.5 * spacing)
                                      : glm::dmat3(model) * ((first - 0.5) * spacing);
  model[3] = glm::dvec4(corner, 1.0);
  volume->setModelMatrix(model);
  SourceDescription& d = volume->mutableSource();
  d.format = "CCP4/MRC";
  d.reader = "voxflow";
  d.storedType = toString(type) + " (mode " + std::to_string(mode) + ")";
  if (hasOrigin) {
    d.notes.push_back("placed by the ORIGIN field (" + std::to_string(originField.x) + ", " +
                      std::to_string(originField.y) + ", " + std::to_string(originField.z) +
                      " A), not the start indices");
  }
  volume->computeRanges();
  return volume;
}

}  // namespace voxflow::io

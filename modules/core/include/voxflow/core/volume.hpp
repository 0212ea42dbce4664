#pragma once
// A scalar volume on a regular grid (docs/conventions.md §2). Texture space is [0,1]^3 with voxel
// centres at (i + 0.5) / dim; `textureToWorld()` maps it to world space.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/core/representations.hpp"

namespace voxflow {

enum class VoxelFormat { U8, U16, I16, F32 };

std::size_t bytesPerVoxel(VoxelFormat f);
// Full-scale value: 255 (u8), 65535 (u16), 32767 (i16), 1 (f32). GPU UNORM/SNORM textures map it
// to 1, and the generators quantise [0,1] to [0, full scale].
double fullScaleValue(VoxelFormat f);
std::string toString(VoxelFormat f);
VoxelFormat voxelFormatFromString(const std::string& s);  // "u8", "u16", "i16", "f32"

struct ValueRange {
  double min = 0.0;
  double max = 1.0;
  bool operator==(const ValueRange&) const = default;
};

// Number of voxels for `dims`, with every dimension >= 1 and no overflow of the byte count for
// `format`; throws voxflow::Error naming `what` otherwise.
std::size_t checkedVoxelCount(const glm::i64vec3& dims, VoxelFormat format,
                              const std::string& what);

// The anatomical world frame a file's geometry is written in. voxflow's world is RAS for every
// anatomical format (docs/conventions.md §8); readers say which frame they read, and
// io::toVoxflowWorld converts, in one place.
enum class AnatomicalFrame { None, RAS, LPS, LAS };
std::string toString(AnatomicalFrame f);  // "none", "RAS", "LPS", "LAS"

// What a reader found in the file, beyond the voxels: what `voxflow info` prints.
struct SourceDescription {
  std::string format;      // the format table's name: "NRRD", "NIfTI-1/2"
  std::string reader;      // "voxflow" or the library's reader: "VTK vtkMetaImageReader"
  std::string storedType;  // the voxel type in the file: "int32", "float64"
  int components = 1;      // components per voxel in the file
  AnatomicalFrame frame = AnatomicalFrame::None;  // the frame the file's geometry is in
  bool convertedToVoxflowWorld = false;           // set by io::toVoxflowWorld
  int frames = 1;                                 // frames the file holds (4D)
  std::vector<std::string> notes;                 // "scl_slope is NaN: read unscaled"
  // Ranges the header states (an Inviwo .dat's DataRange and ValueRange), which override the
  // ranges found in the voxels; kept for a volume read on demand, whose ranges come later.
  std::optional<ValueRange> statedDataRange, statedValueRange;
};

// A reader that fetches any box of a volume's voxels straight from its file (a raw, NRRD or
// uncompressed NIfTI layout, a NanoVDB or OpenVDB grid's leaves): what lets a rank of a
// distributed run read only its piece (docs/distributed.md, "Each rank reads its piece").
class VoxelRegionReader {
 public:
  virtual ~VoxelRegionReader() = default;
  // Writes the voxels of [lo, hi) to `dst` in the volume's format, x fastest, the rows
  // `rowStride` voxels apart and the slices `sliceStride` voxels apart. `dst` holds zeros, or
  // the same voxels read before, so a reader may leave voxels whose bits are all zero unwritten
  // (a sparse grid's empty space then stays uncommitted memory).
  virtual void read(glm::ivec3 lo, glm::ivec3 hi, std::byte* dst, std::size_t rowStride,
                    std::size_t sliceStride) const = 0;
  // The file and layout, for messages: "piece.nrrd (raw uint16, from byte 212)".
  virtual std::string describe() const = 0;
  // Whether each read decodes the whole file and keeps only the box (a format that cannot be
  // read in parts: read and discard).
  virtual bool readsWholeFile() const { return false; }
  // Bytes taken from the file so far, where they differ from the voxel bytes written (a sparse
  // grid's leaves and nodes); nullopt where each voxel written is a voxel read.
  virtual std::optional<std::uint64_t> fileBytesRead() const { return std::nullopt; }
};

class Volume {
 public:
  // A volume whose voxels stay in the file until they are asked for: voxelsOf() and
  // makeResident() read only the boxes asked for; data() (and everything that reads every
  // voxel) reads the rest first, so no consumer sees a voxel that was not read. Its ranges are
  // the producer's to set (setRanges). Its memory is committed only where voxels were read.
  static std::shared_ptr<Volume> readOnDemand(glm::ivec3 dims, VoxelFormat format,
                                              std::shared_ptr<const VoxelRegionReader> reader);

  // Takes ownership of `data`, which must hold exactly dims.x*dims.y*dims.z voxels of `format`.
  Volume(glm::ivec3 dims, VoxelFormat format, std::vector<std::byte> data);
  // Borrows `data` (dims.x*dims.y*dims.z voxels of `format`) without copying; `keeper` keeps it
  // alive for as long as the volume lives (e.g. a reference to a vtkDataArray). Such a volume
  // has no mutableData().
  Volume(glm::ivec3 dims, VoxelFormat format, const std::byte* data,
         std::shared_ptr<const void> keeper);
  // A copy owns a copy of owned voxels and shares borrowed ones (with their keeper).
  Volume(const Volume& other);
  Volume& operator=(const Volume& other);
  Volume(Volume&& other) noexcept;
  Volume& operator=(Volume&& other) noexcept;
  ~Volume() = default;

  glm::ivec3 dimensions() const { return dims_; }
  VoxelFormat format() const { return format_; }
  std::size_t voxelCount() const;
  const std::byte* data() const { return onDemand_ ? wholeOnDemand() : data_; }
  // For the producer only, before the volume is published; throws for borrowed data.
  std::byte* mutableData();
  std::size_t byteSize() const { return bytes_; }
  bool borrowsData() const { return keeper_ != nullptr; }

  // For a volume read on demand: whether some voxels are still only in the file.
  bool readsOnDemand() const;
  // The voxels of [lo, hi) (clamped to the volume), x fastest: copied from memory, or read
  // from the file for a volume read on demand (and not kept).
  std::vector<std::byte> voxelsOf(glm::ivec3 lo, glm::ivec3 hi) const;
  // Reads the voxels of [lo, hi) (clamped) into the array residentData() points to, where they
  // stay; a no-op for other volumes. Thread-safe.
  void makeResident(glm::ivec3 lo, glm::ivec3 hi) const;
  // The voxel array (x fastest) without reading the rest: valid only inside the boxes made
  // resident (all of it for a volume in memory).
  const std::byte* residentData() const { return data_; }
  // Bytes read from the file on demand so far: the voxel bytes, or what the region reader says
  // it read (VoxelRegionReader::fileBytesRead); 0 for other volumes.
  std::uint64_t bytesReadOnDemand() const;
  // The region reader of a volume read on demand, else null.
  const VoxelRegionReader* regionReader() const;

  // World units per voxel along each axis (before `modelMatrix`).
  glm::dvec3 spacing() const { return spacing_; }
  void setSpacing(glm::dvec3 spacing);
  // Places the volume's box (origin at its corner, extent dims*spacing) in world space.
  // Default: a translation that centres the box on the world origin.
  glm::dmat4 modelMatrix() const { return model_; }
  void setModelMatrix(const glm::dmat4& m) { model_ = m; }
  glm::dvec3 extent() const { return glm::dvec3(dims_) * spacing_; }
  glm::dmat4 textureToWorld() const;
  // The sphere through the world-space box's corners: what a camera with `fit: volume` frames.
  struct Sphere {
    glm::dvec3 centre;
    double radius;
  };
  Sphere boundingSphere() const;
  // Smallest world-space distance between neighbouring voxel centres: the reference length of
  // transfer-function opacity and the base of the ray-casting step (docs/conventions.md §5).
  double referenceLength() const;

  // Range of the finite values actually present.
  ValueRange dataRange() const { return dataRange_; }
  void setDataRange(ValueRange r) { dataRange_ = r; }
  // Range mapped to the transfer function's [0,1] (defaults to the data range).
  ValueRange valueRange() const { return valueRange_; }
  void setValueRange(ValueRange r) { valueRange_ = r; }
  // Count of NaN / Inf voxels (f32 only), found when the data range is computed.
  std::size_t nonFiniteCount() const { return nonFinite_; }

  // Computes data range and non-finite count from the voxels (multithreaded); also sets the
  // value range to the data range.
  void computeRanges();
  // Sets what computeRanges() would find, for producers that know it without a pass over the
  // voxels (a sparse file's leaves and tiles); also sets the value range to the data range.
  void setRanges(ValueRange data, std::size_t nonFinite);

  double voxelAsDouble(std::size_t index) const;
  // The same from residentData(), without reading the rest of a volume read on demand: valid
  // only inside the boxes made resident.
  double residentVoxelAsDouble(std::size_t index) const;
  double voxelAsDouble(int x, int y, int z) const {
    return voxelAsDouble((static_cast<std::size_t>(z) * dims_.y + y) * dims_.x + x);
  }

  // An optional colour per voxel (RGBA8, 4 bytes per voxel in the voxels' order), read from
  // an RGB(A) file with `component: colour`: the colour of each sample, where the scalar voxels
  // (the file's alpha, or the luminance of RGB) give its opacity through the transfer function
  // (docs/user-guide.md, "Colour volumes"). Shared between copies.
  bool hasColour() const { return colour_ != nullptr; }
  const std::uint8_t* colour() const { return colour_ ? colour_->data() : nullptr; }
  // Takes `rgba` (4 * voxelCount() bytes; throws otherwise).
  void setColour(std::vector<std::uint8_t> rgba);
  // The colour at voxel index `index` in [0, 1] (the volume must have colour).
  glm::dvec3 colourAt(std::size_t index) const;

  const RepresentationCache& representations() const { return reps_; }

  // What the reader found (empty for generated volumes).
  const SourceDescription& source() const { return source_; }
  SourceDescription& mutableSource() { return source_; }

  // A process-wide unique number for this volume's content, never reused (unlike its address,
  // which a later volume can land on after this one is freed): every constructor and assignment
  // takes a fresh one. What caches of derived data (reference images, GPU uploads) key on.
  std::uint64_t identity() const { return identity_; }

 private:
  struct OnDemand;
  const std::byte* wholeOnDemand() const;
  std::shared_ptr<OnDemand> onDemand_;  // shared by copies, like borrowed voxels
  glm::ivec3 dims_;
  VoxelFormat format_;
  std::vector<std::byte> owned_;
  std::shared_ptr<const void> keeper_;  // set when the data is borrowed
  const std::byte* data_ = nullptr;
  std::size_t bytes_ = 0;
  glm::dvec3 spacing_{1.0};
  glm::dmat4 model_;
  ValueRange dataRange_;
  ValueRange valueRange_;
  std::size_t nonFinite_ = 0;
  SourceDescription source_;
  std::shared_ptr<const std::vector<std::uint8_t>> colour_;
  RepresentationCache reps_;
  std::uint64_t identity_ = nextIdentity();
  static std::uint64_t nextIdentity();
};

}  // namespace voxflow

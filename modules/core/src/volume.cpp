#include "voxflow/core/volume.hpp"

#include "voxflow/core/identity.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <glm/gtc/matrix_transform.hpp>

#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"

namespace voxflow {

std::size_t bytesPerVoxel(VoxelFormat f) {
  switch (f) {
    case VoxelFormat::U8:
      return 1;
    case VoxelFormat::U16:
    case VoxelFormat::I16:
      return 2;
    case VoxelFormat::F32:
      return 4;
  }
  return 1;
}

double fullScaleValue(VoxelFormat f) {
  switch (f) {
    case VoxelFormat::U8:
      return 255.0;
    case VoxelFormat::U16:
      return 65535.0;
    case VoxelFormat::I16:
      return 32767.0;
    case VoxelFormat::F32:
      return 1.0;
  }
  return 1.0;
}

std::string toString(AnatomicalFrame f) {
  switch (f) {
    case AnatomicalFrame::None:
      return "none";
    case AnatomicalFrame::RAS:
      return "RAS";
    case AnatomicalFrame::LPS:
      return "LPS";
    case AnatomicalFrame::LAS:
      return "LAS";
  }
  return "?";
}

std::string toString(VoxelFormat f) {
  switch (f) {
    case VoxelFormat::U8:
      return "u8";
    case VoxelFormat::U16:
      return "u16";
    case VoxelFormat::I16:
      return "i16";
    case VoxelFormat::F32:
      return "f32";
  }
  return "?";
}

VoxelFormat voxelFormatFromString(const std::string& s) {
  if (s == "u8") return VoxelFormat::U8;
  if (s == "u16") return VoxelFormat::U16;
  if (s == "i16") return VoxelFormat::I16;
  if (s == "f32") return VoxelFormat::F32;
  throw Error("unknown voxel format '" + s + "' (expected u8, u16, i16 or f32)");
}

std::size_t checkedVoxelCount(const glm::i64vec3& dims, VoxelFormat format,
                              const std::string& what) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) {
      throw Error(what + ": dimensions must be positive, got " + std::to_string(dims.x) + " x " +
                  std::to_string(dims.y) + " x " + std::to_string(dims.z));
    }
  }
  std::size_t count = 1;
  std::size_t bytes = 0;
  for (int i = 0; i < 3; ++i) {
    if (__builtin_mul_overflow(count, static_cast<std::size_t>(dims[i]), &count)) count = 0;
  }
  if (count == 0 || __builtin_mul_overflow(count, bytesPerVoxel(format), &bytes) ||
      bytes > (std::numeric_limits<std::size_t>::max() >> 1)) {
    throw Error(what + ": dimensions " + std::to_string(dims.x) + " x " + std::to_string(dims.y) +
                " x " + std::to_string(dims.z) + " overflow the addressable size");
  }
  // Texture coordinates and shader indices are 32-bit: keep each axis within int range.
  for (int i = 0; i < 3; ++i) {
    if (dims[i] > std::numeric_limits<int>::max()) {
      throw Error(what + ": dimension " + std::to_string(dims[i]) + " exceeds 2^31-1");
    }
  }
  return count;
}

std::uint64_t nextIdentity() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}

std::uint64_t Volume::nextIdentity() {
  return voxflow::nextIdentity();
}

// The voxels of a volume read on demand: the whole array in anonymous memory, committed only
// where a box was read, and the boxes read so far.
struct Volume::OnDemand {
  std::shared_ptr<const VoxelRegionReader> reader;
  std::byte* memory = nullptr;
  std::size_t bytes = 0;
  glm::ivec3 dims{0};
  std::size_t voxelBytes = 1;
  std::mutex mutex;
  std::vector<std::pair<glm::ivec3, glm::ivec3>> resident;
  std::atomic<bool> complete{false};
  std::atomic<std::uint64_t> bytesRead{0};
  std::uint64_t heldBytes = 0;

  static std::string boxText(glm::ivec3 v) {
    return std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.z);
  }
  ~OnDemand() {
    if (memory) munmap(memory, bytes);
  }
  bool holds(glm::ivec3 lo, glm::ivec3 hi) const {
    if (complete.load(std::memory_order_acquire)) return true;
    for (const auto& [a, b] : resident) {
      if (glm::all(glm::lessThanEqual(a, lo)) && glm::all(glm::lessThanEqual(hi, b))) return true;
    }
    return false;
  }
  void ensure(glm::ivec3 lo, glm::ivec3 hi) {
    if (glm::any(glm::lessThanEqual(hi, lo)) || complete.load(std::memory_order_acquire)) return;
    std::lock_guard lock(mutex);
    if (holds(lo, hi)) return;
    // What this process holds: every box read so far and this one (overlaps counted twice, so
    // never less than the truth).
    const glm::u64vec3 n(hi - lo);
    const std::uint64_t boxBytes = n.x * n.y * n.z * voxelBytes;
    requireMemory(heldBytes + boxBytes, lo == glm::ivec3(0) && hi == dims
                                            ? "the voxels of " + reader->describe()
                                            : "the voxels of " + reader->describe() +
                                                  " read so far and [" + boxText(lo) + ", " +
                                                  boxText(hi) + ")");
    const std::size_t row = static_cast<std::size_t>(dims.x);
    const std::size_t slice = row * static_cast<std::size_t>(dims.y);
    reader->read(lo, hi,
                 memory + (static_cast<std::size_t>(lo.z) * slice +
                           static_cast<std::size_t>(lo.y) * row + static_cast<std::size_t>(lo.x)) *
                              voxelBytes,
                 row, slice);
    bytesRead += boxBytes;
    heldBytes += boxBytes;
    resident.emplace_back(lo, hi);
    if (lo == glm::ivec3(0) && hi == dims) complete.store(true, std::memory_order_release);
  }
};

std::shared_ptr<Volume> Volume::readOnDemand(glm::ivec3 dims, VoxelFormat format,
                                             std::shared_ptr<const VoxelRegionReader> reader) {
  if (!reader) throw Error("a volume read on demand needs its region reader");
  const std::size_t bytes =
      checkedVoxelCount(glm::i64vec3(dims), format, "volume") * bytesPerVoxel(format);
  auto state = std::make_shared<OnDemand>();
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                      MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (memory == MAP_FAILED) {
    throw Error("cannot reserve " + std::to_string(bytes >> 20) + " MiB of address space for " +
                    reader->describe(),
                {}, ErrorKind::Resource);
  }
  state->memory = static_cast<std::byte*>(memory);
  state->bytes = bytes;
  state->dims = dims;
  state->voxelBytes = bytesPerVoxel(format);
  state->reader = std::move(reader);
  auto volume = std::make_shared<Volume>(dims, format, state->memory, state);
  volume->onDemand_ = std::move(state);
  return volume;
}

const std::byte* Volume::wholeOnDemand() const {
  onDemand_->ensure(glm::ivec3(0), dims_);
  return data_;
}

bool Volume::readsOnDemand() const {
  return onDemand_ && !onDemand_->complete.load(std::memory_order_acquire);
}

void Volume::makeResident(glm::ivec3 lo, glm::ivec3 hi) const {
  if (onDemand_) onDemand_->ensure(glm::max(lo, glm::ivec3(0)), glm::min(hi, dims_));
}

std::uint64_t Volume::bytesReadOnDemand() const {
  if (!onDemand_) return 0;
  if (const auto fromFile = onDemand_->reader->fileBytesRead()) return *fromFile;
  return onDemand_->bytesRead.load();
}

const VoxelRegionReader* Volume::regionReader() const {
  return onDemand_ ? onDemand_->reader.get() : nullptr;
}

std::vector<std::byte> Volume::voxelsOf(glm::ivec3 lo, glm::ivec3 hi) const {
  lo = glm::max(lo, glm::ivec3(0));
  hi = glm::max(glm::min(hi, dims_), lo);
  const glm::u64vec3 n(hi - lo);
  const std::size_t vb = bytesPerVoxel(format_);
  std::vector<std::byte> out(n.x * n.y * n.z * vb);
  if (out.empty()) return out;
  bool inMemory = !onDemand_;
  if (onDemand_) {
    std::lock_guard lock(onDemand_->mutex);
    inMemory = onDemand_->holds(lo, hi);
  }
  if (!inMemory) {
    onDemand_->reader->read(lo, hi, out.data(), n.x, n.x * n.y);
    onDemand_->bytesRead += out.size();
    return out;
  }
  for (std::size_t z = 0; z < n.z; ++z) {
    for (std::size_t y = 0; y < n.y; ++y) {
      const std::size_t from =
          ((static_cast<std::size_t>(lo.z) + z) * static_cast<std::size_t>(dims_.y) +
           static_cast<std::size_t>(lo.y) + y) *
              static_cast<std::size_t>(dims_.x) +
          static_cast<std::size_t>(lo.x);
      std::memcpy(out.data() + (z * n.y + y) * n.x * vb, data_ + from * vb, n.x * vb);
    }
  }
  return out;
}

Volume::Volume(glm::ivec3 dims, VoxelFormat format, std::vector<std::byte> data)
    : dims_(dims), format_(format), owned_(std::move(data)) {
  const std::size_t count = checkedVoxelCount(glm::i64vec3(dims), format, "volume");
  if (owned_.size() != count * bytesPerVoxel(format)) {
    throw Error("volume data holds " + std::to_string(owned_.size()) + " bytes, expected " +
                std::to_string(count * bytesPerVoxel(format)));
  }
  data_ = owned_.data();
  bytes_ = owned_.size();
  model_ = glm::translate(glm::dmat4(1.0), -0.5 * extent());
}

Volume::Volume(glm::ivec3 dims, VoxelFormat format, const std::byte* data,
               std::shared_ptr<const void> keeper)
    : dims_(dims), format_(format), keeper_(std::move(keeper)), data_(data) {
  bytes_ = checkedVoxelCount(glm::i64vec3(dims), format, "volume") * bytesPerVoxel(format);
  if (data_ == nullptr || keeper_ == nullptr) {
    throw Error("a borrowed volume needs its data and an owner that keeps it alive");
  }
  model_ = glm::translate(glm::dmat4(1.0), -0.5 * extent());
}

Volume::Volume(const Volume& other)
    : onDemand_(other.onDemand_),
      dims_(other.dims_),
      format_(other.format_),
      owned_(other.owned_),
      keeper_(other.keeper_),
      data_(other.keeper_ ? other.data_ : owned_.data()),
      bytes_(other.bytes_),
      spacing_(other.spacing_),
      model_(other.model_),
      dataRange_(other.dataRange_),
      valueRange_(other.valueRange_),
      nonFinite_(other.nonFinite_),
      source_(other.source_),
      colour_(other.colour_) {}

Volume& Volume::operator=(const Volume& other) {
  if (this != &other) *this = Volume(other);
  return *this;
}

Volume::Volume(Volume&& other) noexcept
    : onDemand_(std::move(other.onDemand_)),
      dims_(other.dims_),
      format_(other.format_),
      owned_(std::move(other.owned_)),
      keeper_(std::move(other.keeper_)),
      data_(keeper_ ? other.data_ : owned_.data()),
      bytes_(other.bytes_),
      spacing_(other.spacing_),
      model_(other.model_),
      dataRange_(other.dataRange_),
      valueRange_(other.valueRange_),
      nonFinite_(other.nonFinite_),
      source_(std::move(other.source_)),
      colour_(std::move(other.colour_)) {
  other.identity_ = nextIdentity();  // the moved-from volume holds other (no) content now
  other.data_ = nullptr;
  other.bytes_ = 0;
}

Volume& Volume::operator=(Volume&& other) noexcept {
  if (this == &other) return *this;
  onDemand_ = std::move(other.onDemand_);
  dims_ = other.dims_;
  format_ = other.format_;
  owned_ = std::move(other.owned_);
  keeper_ = std::move(other.keeper_);
  data_ = keeper_ ? other.data_ : owned_.data();
  bytes_ = other.bytes_;
  spacing_ = other.spacing_;
  model_ = other.model_;
  dataRange_ = other.dataRange_;
  valueRange_ = other.valueRange_;
  nonFinite_ = other.nonFinite_;
  source_ = std::move(other.source_);
  colour_ = std::move(other.colour_);
  reps_ = RepresentationCache();
  identity_ = nextIdentity();
  other.identity_ = nextIdentity();
  other.data_ = nullptr;
  other.bytes_ = 0;
  return *this;
}

void Volume::setColour(std::vector<std::uint8_t> rgba) {
  if (rgba.size() != 4 * voxelCount()) {
    throw Error("a volume's colour needs 4 bytes per voxel (" + std::to_string(4 * voxelCount()) +
                "), got " + std::to_string(rgba.size()));
  }
  colour_ = std::make_shared<const std::vector<std::uint8_t>>(std::move(rgba));
}

glm::dvec3 Volume::colourAt(std::size_t index) const {
  const std::uint8_t* c = colour_->data() + 4 * index;
  return glm::dvec3(c[0], c[1], c[2]) / 255.0;
}

void Volume::setRanges(ValueRange data, std::size_t nonFinite) {
  dataRange_ = data;
  valueRange_ = data;
  nonFinite_ = nonFinite;
}

std::byte* Volume::mutableData() {
  if (keeper_) throw Error("the volume borrows its data (read-only); copy it to modify voxels");
  return owned_.data();
}

std::size_t Volume::voxelCount() const {
  return static_cast<std::size_t>(dims_.x) * dims_.y * dims_.z;
}

void Volume::setSpacing(glm::dvec3 spacing) {
  for (int i = 0; i < 3; ++i) {
    if (!(spacing[i] > 0.0) || !std::isfinite(spacing[i])) {
      throw Error("voxel spacing must be positive and finite, got (" + std::to_string(spacing.x) +
                  ", " + std::to_string(spacing.y) + ", " + std::to_string(spacing.z) + ")");
    }
  }
  const glm::dvec3 oldCentre = -0.5 * extent();
  const bool centred = model_ == glm::translate(glm::dmat4(1.0), oldCentre);
  spacing_ = spacing;
  if (centred) model_ = glm::translate(glm::dmat4(1.0), -0.5 * extent());
}

Volume::Sphere Volume::boundingSphere() const {
  const glm::dmat4 t = textureToWorld();
  const glm::dvec3 centre(t * glm::dvec4(0.5, 0.5, 0.5, 1.0));
  double radius = 0.0;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 corner(c & 1, (c >> 1) & 1, (c >> 2) & 1, 1.0);
    radius = std::max(radius, glm::length(glm::dvec3(t * corner) - centre));
  }
  return {centre, radius};
}

glm::dmat4 Volume::textureToWorld() const {
  return model_ * glm::scale(glm::dmat4(1.0), extent());
}

double Volume::referenceLength() const {
  const glm::dmat4 m = textureToWorld();
  double len = std::numeric_limits<double>::max();
  for (int i = 0; i < 3; ++i) {
    len = std::min(len, glm::length(glm::dvec3(m[i])) / dims_[i]);
  }
  return len;
}

namespace {
double decodeVoxel(const std::byte* p, VoxelFormat format, std::size_t i) {
  switch (format) {
    case VoxelFormat::U8:
      return static_cast<double>(std::to_integer<std::uint8_t>(p[i]));
    case VoxelFormat::U16: {
      std::uint16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      return v;
    }
    case VoxelFormat::I16: {
      std::int16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      return v;
    }
    case VoxelFormat::F32: {
      float v;
      std::memcpy(&v, p + 4 * i, 4);
      return v;
    }
  }
  return 0.0;
}
}  // namespace

double Volume::voxelAsDouble(std::size_t i) const {
  return decodeVoxel(data(), format_, i);
}

double Volume::residentVoxelAsDouble(std::size_t i) const {
  return decodeVoxel(data_, format_, i);
}

void Volume::computeRanges() {
  struct Acc {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    std::size_t nonFinite = 0;
  };
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, voxelCount(), 1 << 16), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc a) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double v = voxelAsDouble(i);
          if (!std::isfinite(v)) {
            ++a.nonFinite;
            continue;
          }
          a.lo = std::min(a.lo, v);
          a.hi = std::max(a.hi, v);
        }
        return a;
      },
      [](Acc a, const Acc& b) {
        a.lo = std::min(a.lo, b.lo);
        a.hi = std::max(a.hi, b.hi);
        a.nonFinite += b.nonFinite;
        return a;
      });
  nonFinite_ = acc.nonFinite;
  if (acc.lo > acc.hi) {  // no finite voxel at all
    dataRange_ = {0.0, 1.0};
  } else {
    dataRange_ = {acc.lo, acc.hi};
  }
  valueRange_ = dataRange_;
}

}  // namespace voxflow

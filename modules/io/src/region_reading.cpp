#include "voxflow/io/region_reading.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "reader_util.hpp"
#include "voxflow/core/error.hpp"

namespace voxflow::io {

namespace fs = std::filesystem;

namespace {

class PlainVoxelRegions final : public VoxelRegionReader {
 public:
  PlainVoxelRegions(fs::path file, fs::path reportAs, std::uint64_t offset, glm::ivec3 dims,
                    StoredType type, bool swap, Scaling scaling)
      : file_(std::move(file)),
        reportAs_(std::move(reportAs)),
        offset_(offset),
        dims_(dims),
        type_(type),
        swap_(swap),
        scaling_(scaling) {}

  void read(glm::ivec3 lo, glm::ivec3 hi, std::byte* dst, std::size_t rowStride,
            std::size_t sliceStride) const override {
    const int fd = ::open(file_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      throw Error("'" + file_.string() + "' cannot be read: " + std::strerror(errno),
                  detail::fileAt(reportAs_));
    }
    struct Closer {
      int fd;
      ~Closer() { ::close(fd); }
    } closer{fd};
    const std::size_t w = storedBytes(type_);
    const auto nx = static_cast<std::size_t>(hi.x - lo.x);
    const auto ny = static_cast<std::size_t>(hi.y - lo.y);
    const std::size_t row = static_cast<std::size_t>(dims_.x);
    const std::size_t slice = row * static_cast<std::size_t>(dims_.y);
    // Whole rows of a slice are one run in the file; otherwise one run per row.
    const bool wholeRows = lo.x == 0 && hi.x == dims_.x;
    const std::size_t runVoxels = wholeRows ? nx * ny : nx;
    std::vector<std::byte> stored(runVoxels * w);
    for (int z = lo.z; z < hi.z; ++z) {
      for (int y = lo.y; y < hi.y; y += wholeRows ? static_cast<int>(ny) : 1) {
        const std::uint64_t at =
            offset_ + (static_cast<std::uint64_t>(z) * slice + static_cast<std::uint64_t>(y) * row +
                       static_cast<std::uint64_t>(lo.x)) *
                          w;
        readAt(fd, stored.data(), stored.size(), at);
        ConvertedVoxels c =
            convertVoxels(stored.data(), runVoxels, type_, swap_, scaling_, reportAs_);
        const std::size_t vb = bytesPerVoxel(c.format);
        if (c.format == VoxelFormat::F32) infinityToNaN(c.bytes);
        std::byte* out = dst + ((static_cast<std::size_t>(z - lo.z) * sliceStride) +
                                static_cast<std::size_t>(y - lo.y) * rowStride) *
                                   vb;
        const std::size_t rows = wholeRows ? ny : 1;
        for (std::size_t r = 0; r < rows; ++r) {
          std::memcpy(out + r * rowStride * vb, c.bytes.data() + r * nx * vb, nx * vb);
        }
      }
    }
  }

  std::string describe() const override {
    return "'" + file_.filename().string() + "' (plain " + toString(type_) + " voxels from byte " +
           std::to_string(offset_) + ")";
  }

 private:
  void readAt(int fd, std::byte* dst, std::size_t n, std::uint64_t at) const {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t got = ::pread(fd, dst + done, n - done, static_cast<off_t>(at + done));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        throw Error("'" + file_.filename().string() + "' ended (or failed) at byte " +
                        std::to_string(at + done) + " while reading voxels" +
                        (got < 0 ? std::string(": ") + std::strerror(errno) : std::string()),
                    detail::fileAt(reportAs_));
      }
      done += static_cast<std::size_t>(got);
    }
  }
  static void infinityToNaN(std::vector<std::byte>& bytes) {
    for (std::size_t i = 0; i + 4 <= bytes.size(); i += 4) {
      float f;
      std::memcpy(&f, bytes.data() + i, 4);
      if (std::isinf(f)) {
        f = std::numeric_limits<float>::quiet_NaN();
        std::memcpy(bytes.data() + i, &f, 4);
      }
    }
  }

  fs::path file_, reportAs_;
  std::uint64_t offset_;
  glm::ivec3 dims_;
  StoredType type_;
  bool swap_;
  Scaling scaling_;
};

// Each read decodes the whole file (readVolume) and keeps the box.
class WholeFileRegions final : public VoxelRegionReader {
 public:
  WholeFileRegions(fs::path file, ReadOptions options, glm::ivec3 dims, VoxelFormat format)
      : file_(std::move(file)), options_(std::move(options)), dims_(dims), format_(format) {
    options_.onDemand = false;
  }
  void read(glm::ivec3 lo, glm::ivec3 hi, std::byte* dst, std::size_t rowStride,
            std::size_t sliceStride) const override {
    const auto whole = readVolume(file_, options_);
    if (whole->dimensions() != dims_ || whole->format() != format_) {
      throw Error("changed while it was being read (now " + std::to_string(whole->dimensions().x) +
                      " x " + std::to_string(whole->dimensions().y) + " x " +
                      std::to_string(whole->dimensions().z) + " voxels of " +
                      toString(whole->format()) + ")",
                  detail::fileAt(file_));
    }
    const std::size_t vb = bytesPerVoxel(format_);
    const auto nx = static_cast<std::size_t>(hi.x - lo.x);
    for (int z = lo.z; z < hi.z; ++z) {
      for (int y = lo.y; y < hi.y; ++y) {
        const std::size_t from =
            ((static_cast<std::size_t>(z) * dims_.y + static_cast<std::size_t>(y)) * dims_.x +
             static_cast<std::size_t>(lo.x)) *
            vb;
        std::byte* to = dst + (static_cast<std::size_t>(z - lo.z) * sliceStride +
                               static_cast<std::size_t>(y - lo.y) * rowStride) *
                                  vb;
        std::memcpy(to, whole->data() + from, nx * vb);
        if (format_ == VoxelFormat::F32) {
          // As plainVoxelRegions: infinity as NaN, what VolumeSource renders.
          for (std::size_t i = 0; i < nx; ++i) {
            float f;
            std::memcpy(&f, to + 4 * i, 4);
            if (std::isinf(f)) {
              f = std::numeric_limits<float>::quiet_NaN();
              std::memcpy(to + 4 * i, &f, 4);
            }
          }
        }
      }
    }
  }
  std::string describe() const override {
    return "'" + file_.filename().string() + "' (read whole for each part, the rest discarded)";
  }
  bool readsWholeFile() const override { return true; }

 private:
  fs::path file_;
  ReadOptions options_;
  glm::ivec3 dims_;
  VoxelFormat format_;
};

double valueOf(const std::byte* p, VoxelFormat f) {
  switch (f) {
    case VoxelFormat::U8:
      return static_cast<double>(std::to_integer<std::uint8_t>(*p));
    case VoxelFormat::U16: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case VoxelFormat::I16: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case VoxelFormat::F32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
  return 0.0;
}

}  // namespace

std::shared_ptr<const VoxelRegionReader> plainVoxelRegions(const fs::path& dataFile,
                                                           const fs::path& reportAs,
                                                           std::uint64_t offset, glm::ivec3 dims,
                                                           StoredType type, bool swap,
                                                           Scaling scaling) {
  return std::make_shared<PlainVoxelRegions>(dataFile, reportAs.empty() ? dataFile : reportAs,
                                             offset, dims, type, swap, scaling);
}

std::shared_ptr<Volume> readAndDiscard(const fs::path& file, const ReadOptions& options,
                                       std::shared_ptr<Volume> whole) {
  if (whole->hasColour() || whole->readsOnDemand()) return whole;
  auto v = Volume::readOnDemand(
      whole->dimensions(), whole->format(),
      std::make_shared<WholeFileRegions>(file, options, whole->dimensions(), whole->format()));
  v->setSpacing(whole->spacing());
  v->setModelMatrix(whole->modelMatrix());
  v->mutableSource() = whole->source();
  v->setRanges(whole->dataRange(), whole->nonFiniteCount());
  v->setValueRange(whole->valueRange());
  // The block ranges from the voxels in hand, so ESS never asks for them again.
  RangeSummary s = summariseBlockLayers(*whole, 8, 0, (whole->dimensions().z + 7) / 8);
  v->representations().set(std::make_shared<BlockRanges>(std::move(s.blocks)));
  return v;
}

RangeSummary summariseBlockLayers(const Volume& volume, int blockSize, int layerFrom, int layerTo) {
  if (blockSize < 1) throw Error("block ranges need a block size of at least 1");
  const glm::ivec3 dims = volume.dimensions();
  RangeSummary s;
  BlockRanges& b = s.blocks;
  b.blockSize = blockSize;
  b.gridDims = (dims + blockSize - 1) / blockSize;
  b.source = "block ranges read in layers";
  const std::size_t n = static_cast<std::size_t>(b.gridDims.x) * b.gridDims.y * b.gridDims.z;
  constexpr float inf = std::numeric_limits<float>::infinity();
  b.minValue.assign(n, inf);
  b.maxValue.assign(n, -inf);
  s.min = std::numeric_limits<double>::infinity();
  s.max = -s.min;
  layerFrom = std::max(layerFrom, 0);
  layerTo = std::min(layerTo, b.gridDims.z);
  const VoxelFormat f = volume.format();
  const std::size_t vb = bytesPerVoxel(f);
  for (int layer = layerFrom; layer < layerTo; ++layer) {
    const int z0 = layer * blockSize, z1 = std::min(z0 + blockSize, dims.z);
    const std::vector<std::byte> voxels =
        volume.voxelsOf(glm::ivec3(0, 0, z0), glm::ivec3(dims.x, dims.y, z1));
    for (int z = z0; z < z1; ++z) {
      for (int y = 0; y < dims.y; ++y) {
        const std::byte* rowAt =
            voxels.data() + ((static_cast<std::size_t>(z - z0) * dims.y + y) * dims.x) * vb;
        const std::size_t blockRow =
            (static_cast<std::size_t>(layer) * b.gridDims.y + y / blockSize) * b.gridDims.x;
        for (int x = 0; x < dims.x; ++x) {
          const double v = valueOf(rowAt + static_cast<std::size_t>(x) * vb, f);
          if (!std::isfinite(v)) {
            ++s.nonFinite;
            continue;
          }
          s.min = std::min(s.min, v);
          s.max = std::max(s.max, v);
          const std::size_t i = blockRow + static_cast<std::size_t>(x / blockSize);
          b.minValue[i] = std::min(b.minValue[i], static_cast<float>(v));
          b.maxValue[i] = std::max(b.maxValue[i], static_cast<float>(v));
        }
      }
    }
  }
  b.storedBlocks = n;
  return s;
}

void applySummary(Volume& volume, RangeSummary summary) {
  const ValueRange range = summary.min > summary.max ? ValueRange{0.0, 1.0}  // no finite voxel
                                                     : ValueRange{summary.min, summary.max};
  volume.setRanges(range, static_cast<std::size_t>(summary.nonFinite));
  applyStatedRanges(volume);
  volume.representations().set(std::make_shared<BlockRanges>(std::move(summary.blocks)));
}

void applyStatedRanges(Volume& volume) {
  const SourceDescription& s = volume.source();
  if (s.statedDataRange) {
    volume.setDataRange(*s.statedDataRange);
    volume.setValueRange(*s.statedDataRange);
  }
  if (s.statedValueRange) volume.setValueRange(*s.statedValueRange);
}

}  // namespace voxflow::io

// NanoVDB grids (.nvdb; Debian's libnanovdb-dev, header-only, with zlib for ZIP-coded files).
#include <nanovdb/NanoVDB.h>
#include <iostream>  // GridValidator.h uses std::cerr without including it

#include <nanovdb/util/GridValidator.h>
#include <nanovdb/util/IO.h>

#include <tbb/parallel_for.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>

#include "byte_source.hpp"
#include "reader_util.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/sparse_volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {
namespace fs = std::filesystem;
using detail::fileAt;

bool isNanoVdbFile(const fs::path& file) {
  return detail::hasSuffix(file, ".nvdb");
}

namespace {

// NanoVDB's reader trusts the file: it allocates the grid size a header states, reads name
// lengths as given and walks the tree by the offsets stored in it. So the first segment's
// header and grid records are checked here against the file's length and the memory budget,
// and the grid read is validated (checksum and structure) before any of it is used.
struct NanoVdbLayout {
  nanovdb::io::Codec codec = nanovdb::io::Codec::NONE;
  std::uint64_t gridOffset = 0;  // where the first grid's data begins in the file
  std::uint64_t gridSize = 0;    // its bytes in memory (and in the file, uncompressed)
};

NanoVdbLayout checkNanoVdbHeader(const fs::path& file) {
  detail::ByteSource source(file, {}, detail::ByteSource::Encoding::Plain);
  if (!source.knownSize()) throw Error("a NanoVDB file must be a regular file", fileAt(file));
  const std::uint64_t size = *source.knownSize();
  std::vector<std::byte> head;
  auto take = [&](std::uint64_t bytes, const char* what) {
    head.clear();
    if (source.read(head, bytes) < bytes) {
      throw Error(
          std::string("the file ends inside ") + what + " (" + std::to_string(size) + " bytes)",
          fileAt(file));
    }
  };
  nanovdb::io::Header header;
  take(sizeof header, "the NanoVDB header");
  std::memcpy(&header, head.data(), sizeof header);
  if (header.magic != NANOVDB_MAGIC_NUMBER) {
    throw Error("not a NanoVDB file (no NanoVDB magic number)", fileAt(file));
  }
  if (header.version.getMajor() != NANOVDB_MAJOR_VERSION_NUMBER) {
    throw Error("NanoVDB major version " + std::to_string(header.version.getMajor()) +
                    " is not the " + std::to_string(NANOVDB_MAJOR_VERSION_NUMBER) +
                    " voxflow reads",
                fileAt(file));
  }
  if (header.gridCount == 0) throw Error("the NanoVDB file holds no grid", fileAt(file));
  nanovdb::io::MetaData first{};
  for (int g = 0; g < header.gridCount; ++g) {
    nanovdb::io::MetaData m;
    take(sizeof m, "a grid record");
    std::memcpy(&m, head.data(), sizeof m);
    if (g == 0) first = m;
    if (m.nameSize > size - source.consumed() || m.nameSize > (1u << 20)) {
      throw Error("a grid name of " + std::to_string(m.nameSize) + " bytes is longer than the file",
                  fileAt(file));
    }
    // NanoVDB reads the name with strlen: it must end in a NUL within its stated size.
    take(m.nameSize, "a grid name");
    if (m.nameSize == 0 || head[m.nameSize - 1] != std::byte{0}) {
      throw Error("a grid name is not terminated within its stated size", fileAt(file));
    }
  }
  NanoVdbLayout layout{header.codec, source.consumed(), first.gridSize};
  if (first.fileSize > size - source.consumed()) {
    throw Error("the first grid's " + std::to_string(first.fileSize) +
                    " bytes run past the end of the file",
                fileAt(file));
  }
  // A compressed grid is chunks of [u64 size][size bytes]: NanoVDB allocates each stated size.
  if (header.codec != nanovdb::io::Codec::NONE) {
    std::uint64_t left = first.fileSize;
    // At least one chunk: NanoVDB reads a chunk size even where the grid's data is empty.
    if (left < sizeof(std::uint64_t)) {
      throw Error("the first grid's compressed data is " + std::to_string(left) +
                      " bytes, too short for a chunk",
                  fileAt(file));
    }
    while (left > 0) {
      std::uint64_t chunk = 0;
      take(sizeof chunk, "a compressed chunk's size");
      std::memcpy(&chunk, head.data(), sizeof chunk);
      left -= std::min<std::uint64_t>(left, sizeof chunk);
      if (chunk > left) {
        throw Error("a compressed chunk claims " + std::to_string(chunk) +
                        " bytes, more than the grid's data in the file",
                    fileAt(file));
      }
      source.skip(chunk);
      left -= chunk;
      if (header.codec == nanovdb::io::Codec::ZIP) break;  // one chunk for ZIP
    }
  }
  // A grid smaller than its own header would be read past its end.
  if (first.gridSize < sizeof(nanovdb::GridData) + sizeof(nanovdb::TreeData<3>)) {
    throw Error("the first grid's size of " + std::to_string(first.gridSize) +
                    " bytes is smaller than a NanoVDB grid header",
                fileAt(file));
  }
  return layout;
}

// The grid's active box and index-to-world map (voxel centres at integer coordinates): what the
// whole read and the read on demand share. Only the grid's header and root are looked at.
detail::SparseGrid gridGeometry(const nanovdb::FloatGrid& grid, const fs::path& file) {
  detail::SparseGrid sparse;
  sparse.source = "NanoVDB leaves";
  sparse.background = grid.tree().background();
  const auto bbox = grid.indexBBox();
  if (bbox.empty()) throw Error("the grid has no active voxels", fileAt(file));
  sparse.indexMin = {bbox.min()[0], bbox.min()[1], bbox.min()[2]};
  sparse.indexMax = {bbox.max()[0], bbox.max()[1], bbox.max()[2]};
  for (int c = 0; c < 3; ++c) {
    nanovdb::Vec3d e(0.0);
    e[c] = 1.0;
    const nanovdb::Vec3d w = grid.indexToWorldDir(e);
    sparse.axis[c] = {w[0], w[1], w[2]};
  }
  const nanovdb::Vec3d o = grid.indexToWorld(nanovdb::Vec3d(0.0));
  sparse.worldOfIndexZero = {o[0], o[1], o[2]};
  return sparse;
}

using FloatLeaf = nanovdb::NanoLeaf<float>;
using FloatTree = nanovdb::NanoTree<float>;
using FloatRoot = nanovdb::NanoRoot<float>;
using FloatUpper = nanovdb::NanoUpper<float>;
using FloatLower = nanovdb::NanoLower<float>;
constexpr std::uint64_t kGridHeader = sizeof(nanovdb::GridData) + sizeof(FloatTree);

// NanoVDB's name of a grid type; nanovdb::toStr indexes its table by the type unchecked.
std::string gridTypeName(nanovdb::GridType type) {
  if (type < nanovdb::GridType::End) return nanovdb::toStr(type);
  return "unknown (" + std::to_string(static_cast<std::uint32_t>(type)) + ")";
}

[[noreturn]] void damaged(const fs::path& file, const std::string& what) {
  throw Error("the NanoVDB grid is damaged: " + what, fileAt(file));
}

// Where a float grid's nodes and leaves lie, from its header and tree (its first kGridHeader
// bytes), checked against the grid's size: the header, the root and its tiles, the upper nodes,
// the lower nodes, then the leaves, each kind in one run.
struct GridLayout {
  std::uint64_t rootAt = 0;       // byte offsets from the grid's start
  std::uint64_t uppersBegin = 0;  // after the root's tiles
  std::uint64_t lowersBegin = 0;  // everything before it is the root and the upper nodes
  std::uint64_t lowerCount = 0;
  std::uint64_t leavesBegin = 0;  // everything before it is the nodes
  std::uint64_t leafCount = 0;
};

// The grid header of the buffer's first grid (`size` bytes, at least a GridData): its magic,
// its size, and that it is grid 0 of its buffer.
void checkFirstGrid(const void* grid, std::uint64_t size, const fs::path& file) {
  const auto* data = static_cast<const nanovdb::GridData*>(grid);
  if (data->mMagic != NANOVDB_MAGIC_NUMBER) damaged(file, "its grid has no magic number");
  if (data->mGridSize != size) {
    damaged(file, "the grid says it is " + std::to_string(data->mGridSize) +
                      " bytes, the file's grid record " + std::to_string(size));
  }
  if (data->mGridIndex != 0 || data->mGridCount == 0) {
    damaged(file, "its first grid says it is grid " + std::to_string(data->mGridIndex) + " of " +
                      std::to_string(data->mGridCount));
  }
}

GridLayout gridLayout(const std::byte* grid, std::uint64_t size, const fs::path& file) {
  checkFirstGrid(grid, size, file);
  const auto* tree =
      reinterpret_cast<const nanovdb::TreeData<3>*>(grid + sizeof(nanovdb::GridData));
  GridLayout layout;
  // An offset from the tree to its first node of a kind, as one from the grid, within the grid.
  auto from = [&](int level, std::uint64_t count) {
    const std::uint64_t offset = tree->mNodeOffset[level];
    if (count == 0) return std::uint64_t{0};
    if (offset > size || offset + sizeof(nanovdb::GridData) > size ||
        (offset + sizeof(nanovdb::GridData)) % NANOVDB_DATA_ALIGNMENT != 0 ||
        offset + sizeof(nanovdb::GridData) < kGridHeader) {
      damaged(file, "its tree places its nodes outside its " + std::to_string(size) + " bytes");
    }
    return offset + sizeof(nanovdb::GridData);
  };
  layout.leafCount = tree->mNodeCount[0];
  layout.lowerCount = tree->mNodeCount[1];
  layout.leavesBegin = layout.leafCount == 0 ? size : from(0, layout.leafCount);
  layout.lowersBegin = layout.lowerCount == 0 ? layout.leavesBegin : from(1, layout.lowerCount);
  layout.uppersBegin = tree->mNodeCount[2] == 0 ? layout.lowersBegin : from(2, tree->mNodeCount[2]);
  layout.rootAt = from(3, 1);
  if (layout.uppersBegin > layout.lowersBegin ||
      tree->mNodeCount[2] > (layout.lowersBegin - layout.uppersBegin) / sizeof(FloatUpper)) {
    damaged(file, "its upper nodes run into its lower nodes");
  }
  if (layout.leafCount > (size - layout.leavesBegin) / sizeof(FloatLeaf)) {
    damaged(file, "its " + std::to_string(layout.leafCount) + " leaves from byte " +
                      std::to_string(layout.leavesBegin) + " do not fit its " +
                      std::to_string(size) + " bytes");
  }
  if (layout.lowersBegin > layout.leavesBegin ||
      layout.lowerCount > (layout.leavesBegin - layout.lowersBegin) / sizeof(FloatLower)) {
    damaged(file, "its " + std::to_string(layout.lowerCount) + " lower nodes from byte " +
                      std::to_string(layout.lowersBegin) + " run into its leaves");
  }
  if (layout.uppersBegin < sizeof(FloatRoot) ||
      layout.rootAt > layout.uppersBegin - sizeof(FloatRoot)) {
    damaged(file, "its root node lies outside its nodes");
  }
  return layout;
}

// A child `offset` bytes from `node` (itself checked before), of `childSize` bytes, must lie in
// [from, to) of the grid on the 32-byte alignment, and `stride` bytes apart from `from`.
const std::byte* childAt(const std::byte* grid, const void* node, std::int64_t offset,
                         std::uint64_t childSize, std::uint64_t from, std::uint64_t to,
                         const fs::path& file) {
  const auto nodeAt = static_cast<std::uint64_t>(static_cast<const std::byte*>(node) - grid);
  const std::int64_t at = static_cast<std::int64_t>(nodeAt) + offset;
  if (offset < -static_cast<std::int64_t>(nodeAt) || offset > std::int64_t{1} << 62 ||
      at < static_cast<std::int64_t>(from) || to < childSize ||
      static_cast<std::uint64_t>(at) > to - childSize || at % NANOVDB_DATA_ALIGNMENT != 0) {
    damaged(file, "a node's child offset points outside the grid's nodes");
  }
  if ((static_cast<std::uint64_t>(at) - from) % childSize != 0) {
    damaged(file, "a node's child offset falls between two of its kind");
  }
  return grid + at;
}

// Every root tile, and every child offset of the root and the upper nodes (in memory: the grid's
// bytes before its lower nodes), which any lookup follows, must land on an upper or a lower
// node's place. NanoVDB's own validator checks a grid's checksum first, which reads as many root
// tiles as the root claims; NanoVDB's default checksum covers the header and root only, and its
// node check does not look at the leaves' offsets. So a damaged offset would be followed out of
// the grid, whole read or read by leaves: these walks come before either is looked at.
void checkUpperOffsets(const std::byte* grid, const GridLayout& layout, const fs::path& file) {
  const auto* root = reinterpret_cast<const FloatRoot*>(grid + layout.rootAt);
  const std::uint64_t tiles = root->data()->mTableSize;
  if (tiles >
      (layout.uppersBegin - layout.rootAt - sizeof(FloatRoot)) / sizeof(typename FloatRoot::Tile)) {
    damaged(file, "its root's " + std::to_string(tiles) + " tiles run past its nodes");
  }
  const std::uint64_t lowersEnd = layout.lowersBegin + layout.lowerCount * sizeof(FloatLower);
  for (std::uint32_t t = 0; t < tiles; ++t) {
    const auto* tile = root->data()->tile(t);
    if (!tile->isChild()) continue;
    const auto* upper = reinterpret_cast<const FloatUpper*>(childAt(
        grid, root, tile->child, sizeof(FloatUpper), layout.uppersBegin, layout.lowersBegin, file));
    for (std::uint32_t n = 0; n < FloatUpper::SIZE; ++n) {
      if (!upper->data()->mChildMask.isOn(n)) continue;
      childAt(grid, upper, upper->data()->mTable[n].child, sizeof(FloatLower), layout.lowersBegin,
              lowersEnd, file);
    }
  }
}

// Every child offset of the lower node `lower` (in memory) must land on a leaf's place.
void checkLeafOffsets(const std::byte* grid, const FloatLower& lower, const GridLayout& layout,
                      const fs::path& file) {
  const std::uint64_t leavesEnd = layout.leavesBegin + layout.leafCount * sizeof(FloatLeaf);
  for (std::uint32_t m = 0; m < FloatLower::SIZE; ++m) {
    if (!lower.data()->mChildMask.isOn(m)) continue;
    childAt(grid, &lower, lower.data()->mTable[m].child, sizeof(FloatLeaf), layout.leavesBegin,
            leavesEnd, file);
  }
}

// The whole grid in memory: every offset a lookup follows.
void checkNodeOffsets(const std::byte* grid, const GridLayout& layout, const fs::path& file) {
  checkUpperOffsets(grid, layout, file);
  for (std::uint64_t i = 0; i < layout.lowerCount; ++i) {
    checkLeafOffsets(
        grid,
        *reinterpret_cast<const FloatLower*>(grid + layout.lowersBegin + i * sizeof(FloatLower)),
        layout, file);
  }
}

// An uncompressed grid read leaf by leaf. A NanoVDB grid is one block of memory: the header, the
// tree's nodes (root, upper, lower), then the leaves, all placed by offsets. The grid's whole size
// is reserved as anonymous memory. The header, root and upper nodes are read when opened; a lower
// node is read into its place when a box first needs a block under it (so a rank reads the lower
// nodes of its share and its piece, not all of them: 33 KB each, about 1 GB over a dense 4096^3
// grid); a leaf is read from the file (one pread) only when a box needs its block, into a buffer
// of its own. The leaf area of the reserved memory is never touched (its pages stay
// uncommitted), nor are the lower nodes no box needed.
class NanoVdbLeaves final : public detail::SparseBlocks {
 public:
  NanoVdbLeaves(fs::path file, const NanoVdbLayout& layout)
      : file_(std::move(file)), offset_(layout.gridOffset), size_(layout.gridSize) {
    fd_ = ::open(file_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw Error("cannot open the file", fileAt(file_));
    void* memory = mmap(nullptr, size_, PROT_READ | PROT_WRITE,
                        MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (memory == MAP_FAILED) {
      ::close(fd_);
      throw Error("cannot reserve " + std::to_string(size_ >> 20) +
                      " MiB of address space for the NanoVDB grid",
                  fileAt(file_), ErrorKind::Resource);
    }
    memory_ = static_cast<std::byte*>(memory);
    try {
      readNodes();
    } catch (...) {
      munmap(memory_, size_);
      ::close(fd_);
      throw;
    }
  }
  ~NanoVdbLeaves() override {
    munmap(memory_, size_);
    ::close(fd_);
  }
  NanoVdbLeaves(const NanoVdbLeaves&) = delete;
  NanoVdbLeaves& operator=(const NanoVdbLeaves&) = delete;

  const nanovdb::FloatGrid& grid() const {
    return *reinterpret_cast<const nanovdb::FloatGrid*>(memory_);
  }

  void block(glm::ivec3 origin, float* values) const override {
    const auto& tree = grid().tree();
    const nanovdb::Coord ijk(origin.x, origin.y, origin.z);
    // The lower node over the block (a pointer from the upper node in memory), read first.
    const FloatUpper* upper = tree.root().probeChild(ijk);
    const FloatLower* lower = upper ? upper->probeChild(ijk) : nullptr;
    if (lower) ensureRead(*lower);
    const FloatLeaf* placed = lower ? lower->probeChild(ijk) : nullptr;  // not read here
    if (!placed) {
      // A tile or the background: the nodes in memory hold it.
      std::fill(values, values + 512, tree.getValue(ijk));
      return;
    }
    const auto at = static_cast<std::uint64_t>(reinterpret_cast<const std::byte*>(placed) -
                                               memory_);  // checked in readNodes()
    alignas(NANOVDB_DATA_ALIGNMENT) std::byte bytes[sizeof(FloatLeaf)];
    readAt(at, bytes, sizeof bytes, "a leaf");
    bytesRead_ += sizeof bytes;
    const auto* leaf = reinterpret_cast<const FloatLeaf*>(bytes);
    if (leaf->origin() != ijk) {
      throw Error("the NanoVDB grid is damaged: the leaf at byte " + std::to_string(offset_ + at) +
                      " says it starts at voxel (" + std::to_string(leaf->origin()[0]) + ", " +
                      std::to_string(leaf->origin()[1]) + ", " + std::to_string(leaf->origin()[2]) +
                      "), where its node places it at (" + std::to_string(origin.x) + ", " +
                      std::to_string(origin.y) + ", " + std::to_string(origin.z) + ")",
                  fileAt(file_));
    }
    for (int z = 0; z < 8; ++z) {
      for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x)
          values[(z * 8 + y) * 8 + x] = leaf->getValue(ijk.offsetBy(x, y, z));
      }
    }
  }
  std::uint64_t bytesRead() const override { return bytesRead_.load(); }
  std::string describe() const override {
    return "'" + file_.filename().string() + "' (NanoVDB leaves, grid from byte " +
           std::to_string(offset_) + ")";
  }

 private:
  void readAt(std::uint64_t at, std::byte* dst, std::uint64_t bytes, const char* what) const {
    std::uint64_t done = 0;
    while (done < bytes) {
      const ssize_t n =
          ::pread(fd_, dst + done, bytes - done, static_cast<off_t>(offset_ + at + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        throw Error(std::string("the file ends (or cannot be read) inside ") + what + " at byte " +
                        std::to_string(offset_ + at + done) + "; was it changed while being read?",
                    fileAt(file_));
      }
      done += static_cast<std::uint64_t>(n);
    }
  }

  // A lower node is read into its place the first time a block needs it, and its children's
  // offsets checked; it stays (33 KB over 128^3 voxels).
  void ensureRead(const FloatLower& lower) const {
    const auto at = static_cast<std::uint64_t>(reinterpret_cast<const std::byte*>(&lower) -
                                               memory_);  // checked in readNodes()
    const std::uint64_t i = (at - layout_.lowersBegin) / sizeof(FloatLower);
    if (lowerRead_[i].load(std::memory_order_acquire)) return;
    std::lock_guard lock(lowerMutex_);
    if (lowerRead_[i].load(std::memory_order_relaxed)) return;
    readAt(at, memory_ + at, sizeof(FloatLower), "a lower node");
    checkLeafOffsets(memory_, lower, layout_, file_);
    bytesRead_ += sizeof(FloatLower);
    lowerRead_[i].store(1, std::memory_order_release);
  }

  // Reads the header, the root and the upper nodes, and checks everything a lookup will follow
  // to a lower node, then the header's checksum.
  void readNodes() {
    readAt(0, memory_, kGridHeader, "the grid's header");
    const auto* data = reinterpret_cast<const nanovdb::GridData*>(memory_);
    if (data->mMagic == NANOVDB_MAGIC_NUMBER && data->mGridType != nanovdb::GridType::Float) {
      std::string name(data->mGridName, strnlen(data->mGridName, sizeof data->mGridName));
      throw Error("the first grid ('" + name + "') is of type " + gridTypeName(data->mGridType) +
                      "; voxflow reads float grids",
                  fileAt(file_));
    }
    layout_ = gridLayout(memory_, size_, file_);
    // What this rank may come to hold: the root, the upper nodes and every lower node.
    requireMemory(layout_.leavesBegin, "the nodes of the NanoVDB grid of '" + file_.string() + "'");
    readAt(kGridHeader, memory_ + kGridHeader, layout_.lowersBegin - kGridHeader,
           "the grid's root and upper nodes");
    bytesRead_ = layout_.lowersBegin;
    lowerRead_ = std::make_unique<std::atomic<std::uint8_t>[]>(layout_.lowerCount);
    checkUpperOffsets(memory_, layout_, file_);
    if (!nanovdb::isValid(grid(), false, false)) {
      damaged(file_, "the checksum or structure of its header does not hold");
    }
  }

  fs::path file_;
  std::uint64_t offset_, size_;
  int fd_ = -1;
  std::byte* memory_ = nullptr;
  GridLayout layout_;
  std::unique_ptr<std::atomic<std::uint8_t>[]> lowerRead_;  // per lower node: read yet
  mutable std::mutex lowerMutex_;
  mutable std::atomic<std::uint64_t> bytesRead_{0};
};

// A rank of a distributed run reads the nodes and only the leaves its boxes meet
// (ReadOptions::onDemand, docs/distributed.md); the ranges come from the boxes read.
std::shared_ptr<Volume> readNanoVdbLeavesOnDemand(const fs::path& file,
                                                  const NanoVdbLayout& layout) {
  auto leaves = std::make_shared<NanoVdbLeaves>(file, layout);
  try {
    return detail::sparseOnDemand(gridGeometry(leaves->grid(), file), leaves);
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
}

}  // namespace

std::shared_ptr<Volume> readNanoVdbVolume(const fs::path& file, const ReadOptions& options) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
  const NanoVdbLayout layout = checkNanoVdbHeader(file);
  if (options.onDemand && layout.codec == nanovdb::io::Codec::NONE) {
    return readNanoVdbLeavesOnDemand(file, layout);
  }
  requireMemory(layout.gridSize, "the NanoVDB grid of '" + file.string() + "'");
  nanovdb::GridHandle<nanovdb::HostBuffer> handle;
  try {
    handle = nanovdb::io::readGrid(file.string());  // the first grid
  } catch (const std::exception& e) {
    throw Error(std::string("not a readable NanoVDB file: ") + e.what(), fileAt(file));
  }
  // The grid header read must be whole before anything of it is looked at.
  if (handle.size() < sizeof(nanovdb::GridData)) {
    throw Error("the first grid is smaller than a NanoVDB grid header", fileAt(file));
  }
  const nanovdb::GridMetaData* meta = handle.gridMetaData();
  if (!meta) throw Error("the NanoVDB file holds no grid", fileAt(file));
  // NanoVDB finds grid 0 of a buffer by stepping over grids by their stated sizes until a grid
  // says it is grid 0: a first grid that says otherwise was followed past the buffer.
  checkFirstGrid(handle.data(), handle.size(), file);
  const nanovdb::FloatGrid* grid = handle.grid<float>();
  if (grid) {
    const auto* bytes = reinterpret_cast<const std::byte*>(grid);
    checkNodeOffsets(bytes, gridLayout(bytes, handle.size(), file), file);
  }
  if (grid && !nanovdb::isValid(*grid, true, false)) {
    throw Error("the NanoVDB grid is damaged (its checksum or structure does not hold)",
                fileAt(file));
  }
  if (!grid) {
    throw Error(std::string("the first grid ('") + meta->shortGridName() + "') is of type " +
                    gridTypeName(meta->gridType()) + "; voxflow reads float grids",
                fileAt(file));
  }
  const auto& tree = grid->tree();
  detail::SparseGrid sparse = gridGeometry(*grid, file);
  sparse.makeLookup = [grid]() -> std::function<float(const glm::ivec3&)> {
    auto acc = std::make_shared<nanovdb::DefaultReadAccessor<float>>(grid->getAccessor());
    return
        [acc](const glm::ivec3& ijk) { return acc->getValue(nanovdb::Coord(ijk.x, ijk.y, ijk.z)); };
  };
  // The leaves: where the file stores voxels; each one's full range (inactive voxels too).
  const auto* leaves = tree.getFirstNode<0>();
  const std::size_t leafCount = tree.nodeCount(0);
  sparse.leaves.resize(leafCount);
  tbb::parallel_for(std::size_t{0}, leafCount, [&](std::size_t i) {
    const auto& leaf = leaves[i];
    const auto origin = leaf.origin();
    sparse.leaves[i] = detail::leafSummary({origin[0], origin[1], origin[2]},
                                           [&leaf](std::uint32_t v) { return leaf.getValue(v); });
  });
  try {
    return detail::densify(sparse);
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
}

}  // namespace voxflow::io

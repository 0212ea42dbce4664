#include "voxflow/vdb/openvdb_reader.hpp"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <malloc.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/core/isolated.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/sparse_volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::vdb {
namespace fs = std::filesystem;

namespace {
ErrorContext fileAt(const fs::path& file) {
  return fileContext(file.string());
}

// The grid `gridName` (empty: the first float grid) of `file`, read whole by OpenVDB, or, with
// `delayLoad`, its topology only (the leaves' values read when first used).
openvdb::GridBase::Ptr parseOpenVdb(const fs::path& file, const std::string& gridName,
                                    bool delayLoad) {
  openvdb::GridBase::Ptr base;
  std::string names;
  try {
    openvdb::io::File vdb(file.string());
    // A delayed load maps the file; no private copy of it (that would read it all).
    if (delayLoad) vdb.setCopyMaxBytes(0);
    vdb.open(delayLoad);
    for (auto it = vdb.beginName(); it != vdb.endName(); ++it) {
      names += (names.empty() ? "" : ", ") + it.gridName();
    }
    if (gridName.empty()) {
      // The first float grid.
      auto grids = vdb.readAllGridMetadata();
      for (const auto& g : *grids) {
        if (g->isType<openvdb::FloatGrid>()) {
          base = vdb.readGrid(g->getName());
          break;
        }
      }
      if (!base && !grids->empty()) {
        throw Error("no float grid in the file (grids: " + names + "; the first is of type " +
                        (*grids)[0]->type() + "); voxflow reads float grids",
                    fileAt(file));
      }
    } else {
      if (!vdb.hasGrid(gridName)) {
        throw Error("no grid named '" + gridName + "' (grids: " + names + ")", fileAt(file));
      }
      base = vdb.readGrid(gridName);
    }
    vdb.close();
  } catch (const openvdb::Exception& e) {
    throw Error(std::string("not a readable OpenVDB file: ") + e.what(), fileAt(file));
  }
  return base;
}
// Heap bytes in use (glibc: all arenas, and chunks mapped on their own).
std::uint64_t heapInUse() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<std::uint64_t>(m.uordblks) + static_cast<std::uint64_t>(m.hblkhd);
}

// What a parse may leave on the heap after its grid is freed: first uses of OpenVDB's
// registries and caches (the test files left 0.1 to 61 KB). A node lost from the root table is
// at least the root's child, an internal node of 32^3 entries and two masks (over 270 KB; one
// lost with its leaf left 297 KB), so no loss hides below this.
constexpr std::uint64_t kParseResidue = 192 * 1024;

// Parses the file as the reader will (run in the isolated child), then frees the grid and
// checks that the heap is back where it was. OpenVDB 10's RootNode::readTopology stores each
// node it reads at its origin without looking for one there: a damaged root table that names an
// origin twice leaks the earlier node and everything below it (found by fuzzing: a 10 KB file
// leaked 69 MB a read), and the tree that results looks sound. Such a file is refused here, so
// that the parent, which reads the file again, never leaks.
void parseAndCheckForLeaks(const fs::path& file, const std::string& gridName, bool delayLoad) {
  const std::uint64_t before = heapInUse();
  parseOpenVdb(file, gridName, delayLoad).reset();
  const std::uint64_t after = heapInUse();
  if (after > before + kParseResidue) {
    throw Error("damaged: reading it leaves " + std::to_string((after - before) / 1024) +
                    " KB that freeing its grid does not return (a node the file names twice, "
                    "which OpenVDB loses); not read",
                fileAt(file));
  }
}

// A grid read with OpenVDB's delayed loading: its topology (nodes and leaves' masks) is read
// when opened, and each leaf's values are read from the memory-mapped file only when a box
// meets the leaf. OpenVDB keeps a leaf's values once loaded, so a rank holds the leaves of the
// boxes it read (its share of the ranges and its piece), not the rest.
//
// OpenVDB's delayed load of a leaf (LeafBuffer::doLoad) is not exception-safe: when a damaged
// leaf fails to load, the leaf keeps its out-of-core flag over a record already freed, and the
// next look at that leaf, or freeing the tree, frees it again (a crash, found by fuzzing). So
// after a failed load no leaf of the grid is looked at again, and the grid is never freed: it is
// kept, out of every lookup's reach, until the process ends.
class OpenVdbLeaves final : public io::detail::SparseBlocks {
 public:
  OpenVdbLeaves(fs::path file, openvdb::FloatGrid::ConstPtr grid)
      : file_(std::move(file)), grid_(std::move(grid)) {}
  ~OpenVdbLeaves() override {
    if (!failed_.load()) return;
    static std::mutex mutex;
    static auto* kept = new std::vector<openvdb::FloatGrid::ConstPtr>();  // never freed
    std::lock_guard lock(mutex);
    kept->push_back(std::move(grid_));
  }
  OpenVdbLeaves(const OpenVdbLeaves&) = delete;
  OpenVdbLeaves& operator=(const OpenVdbLeaves&) = delete;

  void block(glm::ivec3 origin, float* values) const override {
    if (failed_.load()) {
      // The first failure's reason, whichever thread meets the grid next (boxes are read in
      // parallel, so which error reaches the caller is a race).
      std::lock_guard lock(failureMutex_);
      throw Error(failure_ + " (the grid is not read again)", fileAt(file_));
    }
    const openvdb::Coord ijk(origin.x, origin.y, origin.z);
    const openvdb::FloatTree& tree = grid_->tree();
    const auto* leaf = tree.probeConstLeaf(ijk);
    if (!leaf) {
      std::fill(values, values + 512, tree.getValue(ijk));  // a tile or the background
      return;
    }
    if (leaf->buffer().isOutOfCore()) bytesRead_ += 512 * sizeof(float);
    const float* stored = nullptr;
    try {
      stored = leaf->buffer().data();  // loads the leaf's values
    } catch (const std::exception& e) {
      std::string why = "the leaf at voxel (" + std::to_string(origin.x) + ", " +
                        std::to_string(origin.y) + ", " + std::to_string(origin.z) +
                        ") cannot be read: " + e.what();
      {
        std::lock_guard lock(failureMutex_);
        if (!failed_.load()) failure_ = why;
        failed_ = true;
      }
      throw Error(why, fileAt(file_));
    }
    if (!stored) {
      throw Error("the leaf at voxel (" + std::to_string(origin.x) + ", " +
                      std::to_string(origin.y) + ", " + std::to_string(origin.z) +
                      ") has no values",
                  fileAt(file_));
    }
    // OpenVDB orders a leaf's values z fastest.
    for (int z = 0; z < 8; ++z) {
      for (int y = 0; y < 8; ++y) {
        for (int x = 0; x < 8; ++x) values[(z * 8 + y) * 8 + x] = stored[(x << 6) | (y << 3) | z];
      }
    }
  }
  std::uint64_t bytesRead() const override { return bytesRead_.load(); }
  std::string describe() const override {
    return "'" + file_.filename().string() + "' (OpenVDB grid '" + grid_->getName() +
           "', leaves loaded as needed)";
  }

 private:
  fs::path file_;
  openvdb::FloatGrid::ConstPtr grid_;
  mutable std::atomic<bool> failed_{false};
  mutable std::mutex failureMutex_;
  mutable std::string failure_;  // the first failed leaf's message
  mutable std::atomic<std::uint64_t> bytesRead_{0};
};
}  // namespace

std::shared_ptr<Volume> readOpenVdbVolume(const fs::path& file, const std::string& gridName,
                                          const io::ReadOptions& options) {
  static std::once_flag init;
  std::call_once(init, [] { openvdb::initialize(); });
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
  // OpenVDB allocates what a damaged file's lengths claim (a 10 KB file asked for 8 GB of
  // metadata strings): the file is parsed first in a child process whose address space the
  // memory budget bounds (voxflow/core/isolated.hpp); only a file that parses there, and gives
  // back all it took (parseAndCheckForLeaks), is read here.
  IsolatedOptions isolated;
  isolated.library = "OpenVDB";
  isolated.cpuSeconds = isolatedCpuSeconds(file.string());
  isolated.dataGrowth = checkedSum(memoryBudget(), std::uint64_t{1} << 30, file.string());
  // (Read on demand, the child parses the topology only: the leaves are read later, each one
  // when a box needs it.)
  runIsolated(file.string(), isolated, [&] {
    parseAndCheckForLeaks(file, gridName, options.onDemand);
    return std::string();
  });
  const openvdb::GridBase::Ptr base = parseOpenVdb(file, gridName, options.onDemand);
  if (!base) throw Error("the OpenVDB file holds no grid", fileAt(file));
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  if (!grid) {
    throw Error(
        "grid '" + base->getName() + "' is of type " + base->type() + "; voxflow reads float grids",
        fileAt(file));
  }
  if (!grid->transform().isLinear()) {
    throw Error("grid '" + grid->getName() + "' has a non-linear (frustum) transform",
                fileAt(file));
  }
  const openvdb::CoordBBox bbox = grid->evalActiveVoxelBoundingBox();
  if (bbox.empty())
    throw Error("grid '" + grid->getName() + "' has no active voxels", fileAt(file));

  io::detail::SparseGrid sparse;
  sparse.source = "OpenVDB leaves";
  sparse.background = grid->background();
  sparse.indexMin = {bbox.min().x(), bbox.min().y(), bbox.min().z()};
  sparse.indexMax = {bbox.max().x(), bbox.max().y(), bbox.max().z()};
  const openvdb::math::Transform& xform = grid->transform();
  const openvdb::Vec3d o = xform.indexToWorld(openvdb::Vec3d(0.0));
  sparse.worldOfIndexZero = {o.x(), o.y(), o.z()};
  for (int c = 0; c < 3; ++c) {
    openvdb::Vec3d e(0.0);
    e[c] = 1.0;
    const openvdb::Vec3d w = xform.indexToWorld(e) - o;
    sparse.axis[c] = {w.x(), w.y(), w.z()};
  }
  if (options.onDemand) {
    try {
      return io::detail::sparseOnDemand(sparse, std::make_shared<OpenVdbLeaves>(file, grid));
    } catch (const Error& e) {
      throw e.nestedIn(fileAt(file));
    }
  }
  const openvdb::FloatTree& tree = grid->tree();
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord origin = leaf->origin();
    const auto& l = *leaf;
    sparse.leaves.push_back(io::detail::leafSummary(
        {origin.x(), origin.y(), origin.z()}, [&l](std::uint32_t v) { return l.getValue(v); }));
  }
  sparse.makeLookup = [grid]() -> std::function<float(const glm::ivec3&)> {
    auto acc = std::make_shared<openvdb::FloatGrid::ConstAccessor>(grid->getConstAccessor());
    return
        [acc](const glm::ivec3& ijk) { return acc->getValue(openvdb::Coord(ijk.x, ijk.y, ijk.z)); };
  };
  try {
    return io::detail::densify(sparse);
  } catch (const Error& e) {
    throw e.nestedIn(fileAt(file));
  }
}

void registerReaders() {
  io::registerVolumeReader(
      {"OpenVDB (vdb module)",
       [](const fs::path& f) {
         std::string e = f.extension().string();
         for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
         return e == ".vdb";
       },
       [](const fs::path& f, const io::ReadOptions& o) { return readOpenVdbVolume(f, "", o); }});
}

}  // namespace voxflow::vdb

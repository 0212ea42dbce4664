// NanoVDB grids (.nvdb; Debian's libnanovdb-dev, header-only, with zlib for ZIP-coded files).
#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/IO.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>

#include "reader_util.hpp"
#include "voxflow/core/block_ranges.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/sparse_volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::io {
namespace fs = std::filesystem;
using detail::fileAt;

bool isNanoVdbFile(const fs::path& file) {
  return detail::hasSuffix(file, ".nvdb");
}

std::shared_ptr<Volume> readNanoVdbVolume(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
  nanovdb::GridHandle<nanovdb::HostBuffer> handle;
  try {
    handle = nanovdb::io::readGrid(file.string());  // the first grid
  } catch (const std::exception& e) {
    throw Error(std::string("not a readable NanoVDB file: ") + e.what(), fileAt(file));
  }
  const nanovdb::GridMetaData* meta = handle.gridMetaData();
  if (!meta) throw Error("the NanoVDB file holds no grid", fileAt(file));
  const nanovdb::FloatGrid* grid = handle.grid<float>();
  if (!grid) {
    throw Error(std::string("the first grid ('") + meta->shortGridName() + "') is of type " +
                    nanovdb::toStr(meta->gridType()) + "; voxflow reads float grids",
                fileAt(file));
  }
  const auto& tree = grid->tree();
  detail::SparseGrid sparse;
  sparse.source = "NanoVDB leaves";
  sparse.background = tree.background();
  const auto bbox = grid->indexBBox();
  if (bbox.empty()) throw Error("the grid has no active voxels", fileAt(file));
  sparse.indexMin = {bbox.min()[0], bbox.min()[1], bbox.min()[2]};
  sparse.indexMax = {bbox.max()[0], bbox.max()[1], bbox.max()[2]};
  sparse.makeLookup = [grid]() -> std::function<float(const glm::ivec3&)> {
    auto acc = std::make_shared<nanovdb::DefaultReadAccessor<float>>(grid->getAccessor());
    return
        [acc](const glm::ivec3& ijk) { return acc->getValue(nanovdb::Coord(ijk.x, ijk.y, ijk.z)); };
  };
  // Index space to world: the grid's affine map (voxel centres at integer coordinates).
  for (int c = 0; c < 3; ++c) {
    nanovdb::Vec3d e(0.0);
    e[c] = 1.0;
    const nanovdb::Vec3d w = grid->indexToWorldDir(e);
    sparse.axis[c] = {w[0], w[1], w[2]};
  }
  const nanovdb::Vec3d o = grid->indexToWorld(nanovdb::Vec3d(0.0));
  sparse.worldOfIndexZero = {o[0], o[1], o[2]};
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

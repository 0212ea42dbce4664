// NanoVDB grids (.nvdb; Debian's libnanovdb-dev, header-only, with zlib for ZIP-coded files).
#include <nanovdb/NanoVDB.h>
#include <iostream>  // GridValidator.h uses std::cerr without including it

#include <nanovdb/util/GridValidator.h>
#include <nanovdb/util/IO.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <limits>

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
void checkNanoVdbHeader(const fs::path& file) {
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
  requireMemory(first.gridSize, "the NanoVDB grid of '" + file.string() + "'");
}

}  // namespace

std::shared_ptr<Volume> readNanoVdbVolume(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw Error("volume file not found", fileAt(file));
  checkNanoVdbHeader(file);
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
  const nanovdb::FloatGrid* grid = handle.grid<float>();
  if (grid && !nanovdb::isValid(*grid, true, false)) {
    throw Error("the NanoVDB grid is damaged (its checksum or structure does not hold)",
                fileAt(file));
  }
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

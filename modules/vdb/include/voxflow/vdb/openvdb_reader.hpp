#pragma once
// OpenVDB grids (.vdb) as volumes (the optional vdb module; Debian: libopenvdb-dev). The first
// float grid of the file, or the grid named `gridName`; densified like NanoVDB's over the
// leaf-aligned box of the active voxels, in the grid's world space (its linear transform), with
// the leaves' and tiles' value ranges attached as BlockRanges for ESS.
#include <filesystem>
#include <memory>
#include <string>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::vdb {

// With `options.onDemand`, the grid's topology is read now and each leaf's values only when a
// box meets it (OpenVDB's delayed loading; the ranges are then the caller's).
std::shared_ptr<Volume> readOpenVdbVolume(const std::filesystem::path& file,
                                          const std::string& gridName = "",
                                          const io::ReadOptions& options = {});

// Adds the reader to voxflow::io::readVolume (.vdb).
void registerReaders();

}  // namespace voxflow::vdb

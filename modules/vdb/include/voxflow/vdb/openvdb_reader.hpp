#pragma once
// OpenVDB grids (.vdb) as volumes (the optional vdb module; Debian: libopenvdb-dev). The first
// float grid of the file, or the grid named `gridName`; densified like NanoVDB's over the
// leaf-aligned box of the active voxels, in the grid's world space (its linear transform), with
// the leaves' and tiles' value ranges attached as BlockRanges for ESS.
#include <filesystem>
#include <memory>
#include <string>

#include "voxflow/core/volume.hpp"

namespace voxflow::vdb {

std::shared_ptr<Volume> readOpenVdbVolume(const std::filesystem::path& file,
                                          const std::string& gridName = "");

// Adds the reader to voxflow::io::readVolume (.vdb).
void registerReaders();

}  // namespace voxflow::vdb

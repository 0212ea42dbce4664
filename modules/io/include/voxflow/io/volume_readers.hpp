#pragma once
// Volume file readers: Inviwo-style .dat + .raw, and NRRD (.nrrd with attached data, .nhdr with
// a detached data file; raw and gzip encodings). Every error names the file (and header line).
#include <filesystem>
#include <memory>

#include "voxflow/core/volume.hpp"

namespace voxflow::io {

// Chooses the reader by extension (.dat, .nrrd, .nhdr).
std::shared_ptr<Volume> readVolume(const std::filesystem::path& file);
std::shared_ptr<Volume> readDatVolume(const std::filesystem::path& file);
std::shared_ptr<Volume> readNrrdVolume(const std::filesystem::path& file);

// Writes `volume` as NRRD (raw or gzip encoding) with spacing and the model matrix as space
// directions and origin; used to make test and example data.
void writeNrrdVolume(const Volume& volume, const std::filesystem::path& file, bool gzip);

}  // namespace voxflow::io

#pragma once
// Volume file readers: Inviwo-style .dat + .raw, and NRRD (.nrrd with attached data, .nhdr with
// a detached data file; raw and gzip encodings). Every error names the file (and header line).
#include <filesystem>
#include <memory>
#include <vector>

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

namespace voxflow::io {

// The frames of a volume sequence on disk, in order: either a pattern with one printf-style
// integer field for the frame number ("frames/t_%03d.nrrd", "%d" or "%0Nd"), matched against the
// files of its folder and sorted by number, or a folder whose volume files (.dat, .nrrd, .nhdr)
// sorted by name are the frames. Throws voxflow::Error when nothing matches or the pattern has
// no or several fields.
std::vector<std::filesystem::path> sequenceFramePaths(const std::filesystem::path& patternOrFolder);

}  // namespace voxflow::io

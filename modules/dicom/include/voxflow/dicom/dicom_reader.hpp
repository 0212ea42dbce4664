#pragma once
// DICOM through GDCM (docs/dicom.md): one file or a folder. GDCM parses the files and decodes
// the pixel data in every transfer syntax it supports (uncompressed, deflate, RLE, JPEG baseline
// and lossless, JPEG-LS, JPEG 2000); voxflow places the slices. A file gives one slice, the
// frames of an enhanced or legacy multi-frame image, or the tiles of a Siemens mosaic; the
// slices of the chosen series are ordered along their normal and must be evenly spaced, one
// size, one orientation. Rescale slope/intercept are applied (f32 voxels when they are not 1/0).
// The volume is in DICOM's patient frame (LPS, mm); readVolume converts it to voxflow's world.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/volume.hpp"
#include "voxflow/io/volume_readers.hpp"

namespace voxflow::dicom {

// One series of a folder, as `voxflow info` and the "which series?" error list it.
struct SeriesSummary {
  std::string uid;          // SeriesInstanceUID
  std::string number;       // SeriesNumber
  std::string description;  // SeriesDescription
  std::string modality;
  int files = 0;
  int columns = 0, rows = 0;  // of the first file
  std::string label() const;  // "1.2.3 (#4 'T1 MPRAGE', MR, 176 files, 256x256)"
};

// The series of a folder (or of one file), in SeriesNumber order.
std::vector<SeriesSummary> listSeries(const std::filesystem::path& path);

// `options.series` picks a series by SeriesInstanceUID, SeriesNumber or SeriesDescription; a
// folder of several series without it is an error listing them.
std::shared_ptr<Volume> readDicomVolume(const std::filesystem::path& path,
                                        const io::ReadOptions& options = {});

// Adds the reader to voxflow::io::readVolume.
void registerReaders();

}  // namespace voxflow::dicom

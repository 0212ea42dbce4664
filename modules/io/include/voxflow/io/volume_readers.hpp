#pragma once
// Volume file readers: Inviwo-style .dat + .raw, and NRRD (.nrrd with attached data, .nhdr with
// a detached data file; raw and gzip encodings). Every error names the file (and header line).
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "voxflow/core/error.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::io {

// Which value of a voxel with several components (a vector field, an RGB image, a complex
// MetaImage) becomes the volume's scalar: none (the file must hold one component; several are
// an error naming the count), one component by index, the magnitude (f32), or, for RGB and
// RGBA data, the colour: kept as the volume's colour (Volume::colour), with the alpha (RGBA) or
// the luminance of RGB (f32, Rec. 709 weights) as the scalar that gives opacity.
struct ComponentChoice {
  enum class Kind { Scalar, Index, Magnitude, Colour };
  Kind kind = Kind::Scalar;
  int index = 0;
  // "" (scalar), "0", "1", ..., "magnitude" or "colour" ("color"); throws voxflow::Error
  // otherwise.
  static ComponentChoice parse(const std::string& text);
  // "component 2 of 3", "the magnitude of 3 components"
  std::string describe(int components) const;
  // The error for a file of `components` components when none was chosen.
  Error needsChoice(int components, const std::string& where) const;
  // Throws voxflow::Error (with `where`) unless this choice fits data of `components`
  // components: none chosen for several, an index beyond them, or a choice on one component.
  void requireFits(int components, const ErrorContext& where = {}) const;
  bool operator==(const ComponentChoice&) const = default;
};

struct ReadOptions {
  ComponentChoice component;
  // For a DICOM folder of several series: the SeriesInstanceUID, SeriesNumber or
  // SeriesDescription of the one to read; empty: the folder must hold one. Set for a file of
  // another format, it is an error.
  std::string series;
  // Where the file stores plain voxels of one component (Inviwo .dat + raw, NRRD raw,
  // uncompressed NIfTI), leave them there: the volume is read on demand, box by box
  // (Volume::readOnDemand, voxflow/io/region_reading.hpp), and its ranges are the caller's to
  // set. Other files are read whole, as without it.
  bool onDemand = false;
};

// Chooses the reader by the format table (voxflow/io/volume_formats.hpp; a folder: TIFF slices
// or a DICOM series), then among the readers modules added. Formats of the optional vtk module
// (legacy .vtk, .vti, MetaImage .mha/.mhd, DICOM .dcm files and series folders) and of the
// optional vdb module (OpenVDB .vdb) load that module on first use (voxflow/core/modules.hpp).
// The volume comes in voxflow's world frame (docs/conventions.md §8: io::toVoxflowWorld) with
// a SourceDescription of what was read; the format readers below return the file's own frame.
std::shared_ptr<Volume> readVolume(const std::filesystem::path& file,
                                   const ReadOptions& options = {});

// A reader an optional module adds at run time.
struct VolumeReader {
  std::string name;  // e.g. "MetaImage (VTK)", named in the reader's error messages
  std::function<bool(const std::filesystem::path&)> accepts;
  std::function<std::shared_ptr<Volume>(const std::filesystem::path&, const ReadOptions&)> read;
};
void registerVolumeReader(VolumeReader reader);
// Whether `file` is a DICOM file (by extension or the "DICM" preamble), and whether `path` is a
// folder holding any.
bool isDicomFile(const std::filesystem::path& file);
bool isDicomSeriesFolder(const std::filesystem::path& path);
std::shared_ptr<Volume> readDatVolume(const std::filesystem::path& file,
                                      const ReadOptions& options = {});
std::shared_ptr<Volume> readNrrdVolume(const std::filesystem::path& file,
                                       const ReadOptions& options = {});

// NIfTI-1 and NIfTI-2 (.nii, .nii.gz; single-file, either byte order): the sform (else the
// qform, else the spacings) becomes spacing and model matrix, in the file's world (mm, RAS);
// scl_slope/scl_inter and data types voxflow does not store (int8, int32, uint32, float64) give
// f32 voxels. A 4D file holds frames: `frame` picks one (0 for VolumeSource).
bool isNiftiFile(const std::filesystem::path& file);
std::shared_ptr<Volume> readNiftiVolume(const std::filesystem::path& file, int frame = 0,
                                        const ReadOptions& options = {});
int niftiFrameCount(const std::filesystem::path& file);
// A 4D NIfTI file, its frames handed out one at a time. An uncompressed file of one component
// stays in its file (only the header is read; a frame reads its own bytes when asked for); any
// other is read (and decompressed) once.
class NiftiSequence {
 public:
  explicit NiftiSequence(const std::filesystem::path& file);
  int frames() const { return frames_; }
  // Frame `f`, read whole. With `onDemand`, a frame that stays in the file comes read on demand
  // (ReadOptions::onDemand: its ranges are the caller's), as a rank of a distributed run reads it.
  std::shared_ptr<Volume> frame(int f, const ComponentChoice& component = {},
                                bool onDemand = false) const;

 private:
  std::filesystem::path file_;
  int frames_ = 0;
  std::shared_ptr<const void> data_;
};

// CCP4 / MRC maps (.ccp4, .map, .mrc; modes 0 int8, 1 int16, 2 float32, 6 uint16; either byte
// order): columns, rows and sections reordered to x, y, z by MAPC/MAPR/MAPS; spacing = cell
// edge / sampling (Angstrom); the unit cell's angles give the axes (triclinic cells too); the
// start indices place the box.
bool isCcp4File(const std::filesystem::path& file);
std::shared_ptr<Volume> readCcp4Volume(const std::filesystem::path& file);

// NanoVDB (.nvdb; the first grid, float; plain or ZIP-coded): f32 over the leaf-aligned box of
// the active voxels (tiles and background fill what no leaf stores; memory is committed only
// for leaves and non-zero tiles, voxflow/io/sparse_volume.hpp), in the
// grid's world space (its affine index-to-world map); the leaves' and tiles' value ranges are
// attached as BlockRanges, from which ESSInfoGenerator builds its statistics without a voxel
// pass. With `options.onDemand`, an uncompressed grid is read leaf by leaf as boxes are asked
// for (the nodes when opened, each leaf only when a box meets it; ranges are the caller's); a
// ZIP-coded one is read whole. Throws voxflow::Error when this build has no NanoVDB
// (libnanovdb-dev).
bool isNanoVdbFile(const std::filesystem::path& file);
std::shared_ptr<Volume> readNanoVdbVolume(const std::filesystem::path& file,
                                          const ReadOptions& options = {});

// TIFF stacks (OpenImageIO): a multi-page .tif/.tiff (one page per slice, the first page at
// z = 0) or a folder of single-page slices sorted by name; the first channel; u8, u16 and i16
// kept, other types as f32. The resolution tags give the pixel size (else 1); the slice
// distance, which TIFF does not record, is taken as the pixel size.
bool isTiffStack(const std::filesystem::path& path);
std::shared_ptr<Volume> readTiffStack(const std::filesystem::path& path,
                                      const ReadOptions& options = {});
// Writes `volume` as a multi-page TIFF (one page per slice); used to make test and example data.
void writeTiffStack(const Volume& volume, const std::filesystem::path& file);

// Writes `volume` as NRRD (raw or gzip encoding) with spacing and the model matrix as space
// directions and origin; used to make test and example data.
void writeNrrdVolume(const Volume& volume, const std::filesystem::path& file, bool gzip);

}  // namespace voxflow::io

namespace voxflow::io {

// The frames of a volume sequence on disk, in order: either a pattern with one printf-style
// integer field for the frame number ("frames/t_%03d.nrrd", "%d" or "%0Nd"), matched against the
// files of its folder and sorted by number, or a folder whose volume files (.dat, .nrrd, .nhdr)
// sorted by name are the frames. Throws voxflow::Error when nothing matches, the pattern has
// no or several fields, two files carry one number, or a number is missing between the first
// and the last (unless `skipMissingFrames`: then the files that exist are the frames, in order).
std::vector<std::filesystem::path> sequenceFramePaths(const std::filesystem::path& patternOrFolder,
                                                      bool skipMissingFrames = false);

}  // namespace voxflow::io

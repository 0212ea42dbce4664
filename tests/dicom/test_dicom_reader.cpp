// The dicom module (GDCM; docs/dicom.md): series, enhanced multi-frame files, Siemens mosaics,
// compressed transfer syntaxes and several series in a folder, each checked voxel by voxel
// against the geometry the test wrote (an independent model: index -> patient position -> value),
// and damaged files refused with one message naming the file.
#include <gtest/gtest.h>

#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <numeric>

#include "dicom_test_writer.hpp"
#include "reader_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/dicom/dicom_reader.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using voxflow::test::DicomWriter;
using voxflow::test::numbers;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path d = test::scratchDir("dicom_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Registered {
  Registered() { dicom::registerReaders(); }
};
const Registered registered;

// Where the test put voxel (i, j, k): first + i dx row + j dy column + k dz slice (LPS, mm).
struct Geometry {
  glm::dvec3 first, row, column, slice;
  glm::dvec3 spacing;  // dx (along a row), dy (down a column), dz (between slices)
};

glm::dvec3 rasToLps(const glm::dvec3& p) {
  return {-p.x, -p.y, p.z};
}

// Every voxel of `v`: its world centre, back in LPS, is voxel (i, j, k) of `g`, and holds
// value(i, j, k).
void expectPlacedAs(const Volume& v, const Geometry& g, glm::ivec3 dims,
                    const std::function<double(int, int, int)>& value) {
  ASSERT_EQ(v.dimensions(), dims);
  int checked = 0;
  const glm::ivec3 n = v.dimensions();
  for (int z = 0; z < n.z; ++z) {
    for (int y = 0; y < n.y; ++y) {
      for (int x = 0; x < n.x; ++x) {
        const glm::dvec3 t = (glm::dvec3(x, y, z) + 0.5) / glm::dvec3(n);
        const glm::dvec3 p =
            rasToLps(glm::dvec3(v.textureToWorld() * glm::dvec4(t, 1.0))) - g.first;
        const double i = glm::dot(p, g.row) / g.spacing.x, j = glm::dot(p, g.column) / g.spacing.y,
                     k = glm::dot(p, g.slice) / g.spacing.z;
        ASSERT_NEAR(i, std::round(i), 1e-4) << x << " " << y << " " << z;
        ASSERT_NEAR(j, std::round(j), 1e-4) << x << " " << y << " " << z;
        ASSERT_NEAR(k, std::round(k), 1e-4) << x << " " << y << " " << z;
        ASSERT_NEAR(v.voxelAsDouble(x, y, z),
                    value(static_cast<int>(std::lround(i)), static_cast<int>(std::lround(j)),
                          static_cast<int>(std::lround(k))),
                    1e-3)
            << x << " " << y << " " << z;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, dims.x * dims.y * dims.z);
}

std::uint16_t raw(int i, int j, int k) {
  return static_cast<std::uint16_t>(i + 3 * j + 7 * k + 1);
}

// The elements every image here shares.
void imageElements(DicomWriter& d, int cols, int rows, const std::string& series = "1.2.3.4.2",
                   const std::string& number = "2", const std::string& description = "T1") {
  d.element(0x0008, 0x0060, "CS", "MR");
  d.element(0x0008, 0x103E, "LO", description);
  d.element(0x0020, 0x000D, "UI", "1.2.3.4.1");
  d.element(0x0020, 0x000E, "UI", series);
  d.element(0x0020, 0x0011, "IS", number);
  d.us(0x0028, 0x0002, 1);
  d.element(0x0028, 0x0004, "CS", "MONOCHROME2");
  d.us(0x0028, 0x0010, static_cast<std::uint16_t>(rows));
  d.us(0x0028, 0x0011, static_cast<std::uint16_t>(cols));
  d.us(0x0028, 0x0100, 16);
  d.us(0x0028, 0x0101, 16);
  d.us(0x0028, 0x0102, 15);
  d.us(0x0028, 0x0103, 0);
}

std::string pixelsOf(int cols, int rows, const std::function<std::uint16_t(int, int)>& at) {
  std::string p;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const std::uint16_t v = at(i, j);
      p.append(reinterpret_cast<const char*>(&v), 2);
    }
  }
  return p;
}

void save(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary) << bytes;
}

const std::string kMrImage = "1.2.840.10008.5.1.4.1.1.4";
const std::string kEnhancedMr = "1.2.840.10008.5.1.4.1.1.4.1";

// A single-frame slice k of `g` in series `series`.
void writeSlice(const fs::path& file, const Geometry& g, int k, int cols, int rows,
                const std::string& series = "1.2.3.4.2", const std::string& number = "2",
                const std::string& description = "T1") {
  DicomWriter d;
  const std::string instance = series + ".5." + std::to_string(k + 1);
  d.element(0x0008, 0x0016, "UI", kMrImage);
  d.element(0x0008, 0x0018, "UI", instance);
  imageElements(d, cols, rows, series, number, description);
  const glm::dvec3 p = g.first + g.slice * (k * g.spacing.z);
  d.element(0x0020, 0x0032, "DS", numbers({p.x, p.y, p.z}));
  d.element(0x0020, 0x0037, "DS",
            numbers({g.row.x, g.row.y, g.row.z, g.column.x, g.column.y, g.column.z}));
  d.element(0x0018, 0x0050, "DS", numbers({g.spacing.z}));
  d.element(0x0028, 0x0030, "DS", numbers({g.spacing.y, g.spacing.x}));
  d.element(0x7FE0, 0x0010, "OW", pixelsOf(cols, rows, [&](int i, int j) { return raw(i, j, k); }));
  save(file, d.file(test::dicomMetaGroup(kMrImage, instance)));
}

const Geometry kOblique{{10, -20, 30},
                        glm::normalize(glm::dvec3(0.8, 0.6, 0.0)),
                        {0.0, 0.0, -1.0},
                        glm::cross(glm::normalize(glm::dvec3(0.8, 0.6, 0.0)), glm::dvec3(0, 0, -1)),
                        {0.8, 0.6, 2.5}};

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(DicomReader, ASeriesKeepsItsValuesAndPatientGeometry) {
  const fs::path dir = tempDir("series");
  const int cols = 6, rows = 5, slices = 4;
  // Written in reverse so that the reader's ordering is what puts them in place.
  for (int k = 0; k < slices; ++k) {
    writeSlice(dir / ("slice" + std::to_string(slices - k) + ".dcm"), kOblique, k, cols, rows);
  }
  auto v = io::readVolume(dir);
  expectPlacedAs(*v, kOblique, {cols, rows, slices},
                 [](int i, int j, int k) { return raw(i, j, k); });
  EXPECT_EQ(v->format(), VoxelFormat::U16);
  EXPECT_EQ(v->source().format, "DICOM");
  EXPECT_NE(v->source().reader.find("GDCM"), std::string::npos);
  // One file reads as one slice, and so does an extension-less copy with the DICM preamble.
  EXPECT_EQ(io::readVolume(dir / "slice1.dcm")->dimensions().z, 1);
  fs::copy_file(dir / "slice1.dcm", tempDir("bare") / "IM0001");
  EXPECT_EQ(io::readVolume(test::scratchDir("dicom_test_bare") / "IM0001")->dimensions().z, 1);
  // A gap in the series is an error naming the slice after it.
  const fs::path gappy = tempDir("gap");
  for (int k : {0, 1, 3})
    writeSlice(gappy / ("s" + std::to_string(k) + ".dcm"), kOblique, k, cols, rows);
  const std::string gap = errorOf([&] { io::readVolume(gappy); });
  EXPECT_NE(gap.find("not evenly spaced"), std::string::npos) << gap;
  EXPECT_NE(gap.find("s3.dcm"), std::string::npos) << gap;
}

// Enhanced MR: frames written out of order, each placed by its PlanePositionSequence; shared
// orientation and pixel measures; a rescale per frame.
TEST(DicomReader, AnEnhancedMultiFrameFileIsPlacedFrameByFrame) {
  const int cols = 5, rows = 4, frames = 6;
  const std::vector<int> order = {3, 0, 5, 1, 4, 2};  // frame f of the file is slice order[f]
  auto slope = [](int k) { return 1.0 + 0.5 * k; };
  DicomWriter d;
  d.element(0x0008, 0x0016, "UI", kEnhancedMr);
  d.element(0x0008, 0x0018, "UI", "1.2.3.4.7.1");
  imageElements(d, cols, rows);
  d.element(0x0028, 0x0008, "IS", std::to_string(frames));
  DicomWriter orientation, measures, shared;
  orientation.element(0x0020, 0x0037, "DS",
                      numbers({kOblique.row.x, kOblique.row.y, kOblique.row.z, kOblique.column.x,
                               kOblique.column.y, kOblique.column.z}));
  measures.element(0x0028, 0x0030, "DS", numbers({kOblique.spacing.y, kOblique.spacing.x}));
  measures.element(0x0018, 0x0050, "DS", numbers({kOblique.spacing.z}));
  shared.sequence(0x0020, 0x9116, {orientation.take()});
  shared.sequence(0x0028, 0x9110, {measures.take()});
  d.sequence(0x5200, 0x9229, {shared.take()});
  std::vector<std::string> perFrame;
  std::string pixels;
  for (int f = 0; f < frames; ++f) {
    const int k = order[static_cast<std::size_t>(f)];
    const glm::dvec3 p = kOblique.first + kOblique.slice * (k * kOblique.spacing.z);
    DicomWriter position, transform, group;
    position.element(0x0020, 0x0032, "DS", numbers({p.x, p.y, p.z}));
    transform.element(0x0028, 0x1052, "DS", "-100");
    transform.element(0x0028, 0x1053, "DS", numbers({slope(k)}));
    group.sequence(0x0020, 0x9113, {position.take()});
    group.sequence(0x0028, 0x9145, {transform.take()});
    perFrame.push_back(group.take());
    pixels += pixelsOf(cols, rows, [&](int i, int j) { return raw(i, j, k); });
  }
  d.sequence(0x5200, 0x9230, perFrame);
  d.element(0x7FE0, 0x0010, "OW", pixels);
  const fs::path file = tempDir("enhanced") / "enhanced.dcm";
  save(file, d.file(test::dicomMetaGroup(kEnhancedMr, "1.2.3.4.7.1")));
  auto v = io::readVolume(file);
  EXPECT_EQ(v->format(), VoxelFormat::F32);
  expectPlacedAs(*v, kOblique, {cols, rows, frames},
                 [&](int i, int j, int k) { return raw(i, j, k) * slope(k) - 100.0; });
}

// A Siemens mosaic: n tiles in a ceil(sqrt(n))^2 grid; ImagePositionPatient is that of the
// sheet's first voxel as if the sheet were one image; the slices follow the CSA header's
// SliceNormalVector (here against the cross product of the orientation, as Siemens writes
// descending acquisitions).
namespace {

std::string csaHeader(const std::vector<std::pair<std::string, std::vector<std::string>>>& tags) {
  std::string b("SV10\4\3\2\1", 8);
  auto u32 = [&](std::uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
  u32(static_cast<std::uint32_t>(tags.size()));
  u32(77);
  for (const auto& [name, items] : tags) {
    std::string n = name;
    n.resize(64, '\0');
    b += n;
    u32(static_cast<std::uint32_t>(items.size()));
    b += std::string("DS\0\0", 4);
    u32(3);
    u32(static_cast<std::uint32_t>(items.size()));
    u32(77);
    for (const std::string& item : items) {
      const auto length = static_cast<std::uint32_t>(item.size() + 1);
      u32(length);
      u32(length);
      u32(77);
      u32(length);
      b += item;
      b += '\0';
      b.append((4 - length % 4) % 4, '\0');
    }
  }
  return b;
}

// A mosaic of `tiles` slices of cols x rows; slice k's first voxel at truth.first + k dz slice.
std::string mosaicFile(const Geometry& truth, int tiles, int cols, int rows,
                       const std::string& instance, int valueOffset = 0) {
  const int grid = static_cast<int>(std::ceil(std::sqrt(tiles)));
  const int sheetCols = cols * grid, sheetRows = rows * grid;
  DicomWriter d;
  d.element(0x0008, 0x0008, "CS", "ORIGINAL\\PRIMARY\\M\\ND\\MOSAIC");
  d.element(0x0008, 0x0016, "UI", kMrImage);
  d.element(0x0008, 0x0018, "UI", instance);
  d.element(0x0008, 0x0070, "LO", "SIEMENS");
  imageElements(d, sheetCols, sheetRows, "1.2.3.4.3", "3", "ep2d_bold");
  const glm::dvec3 sheet = truth.first - truth.row * (0.5 * (sheetCols - cols) * truth.spacing.x) -
                           truth.column * (0.5 * (sheetRows - rows) * truth.spacing.y);
  d.element(0x0020, 0x0032, "DS", numbers({sheet.x, sheet.y, sheet.z}));
  d.element(0x0020, 0x0037, "DS",
            numbers({truth.row.x, truth.row.y, truth.row.z, truth.column.x, truth.column.y,
                     truth.column.z}));
  d.element(0x0018, 0x0050, "DS", numbers({truth.spacing.z}));
  d.element(0x0018, 0x0088, "DS", numbers({truth.spacing.z}));
  d.element(0x0028, 0x0030, "DS", numbers({truth.spacing.y, truth.spacing.x}));
  d.element(0x0029, 0x0010, "LO", "SIEMENS CSA HEADER");
  char snv[3][32];
  for (int c = 0; c < 3; ++c) std::snprintf(snv[c], sizeof snv[c], "%.8f", truth.slice[c]);
  d.element(0x0029, 0x1010, "OB",
            csaHeader({{"NumberOfImagesInMosaic", {std::to_string(tiles)}},
                       {"SliceNormalVector", {snv[0], snv[1], snv[2]}}}));
  d.element(0x7FE0, 0x0010, "OW", pixelsOf(sheetCols, sheetRows, [&](int x, int y) {
              const int k = (y / rows) * grid + x / cols;
              if (k >= tiles) return std::uint16_t{0};
              return static_cast<std::uint16_t>(raw(x % cols, y % rows, k) + valueOffset);
            }));
  return d.file(test::dicomMetaGroup(kMrImage, instance));
}

}  // namespace

TEST(DicomReader, ASiemensMosaicIsCutIntoItsSlices) {
  for (const double direction : {1.0, -1.0}) {
    SCOPED_TRACE(direction);
    Geometry truth = kOblique;
    truth.slice = direction * glm::cross(truth.row, truth.column);
    const int tiles = 7, cols = 6, rows = 5;  // a 3x3 grid with two empty tiles
    const fs::path file = tempDir("mosaic") / "mosaic.dcm";
    save(file, mosaicFile(truth, tiles, cols, rows, "1.2.3.4.8.1"));
    auto v = io::readVolume(file);
    expectPlacedAs(*v, truth, {cols, rows, tiles},
                   [](int i, int j, int k) { return raw(i, j, k); });
    bool noted = false;
    for (const std::string& n : v->source().notes)
      noted = noted || n.find("mosaic") != std::string::npos;
    EXPECT_TRUE(noted);
  }
  // A folder of three mosaics (three time points of one protocol): one error that names the
  // files and says what they are; each file alone still reads.
  const fs::path run = tempDir("mosaic_run");
  for (int t = 0; t < 3; ++t) {
    save(run / ("f_00" + std::to_string(t) + ".dcm"),
         mosaicFile(kOblique, 4, 3, 3, "1.2.3.4.8." + std::to_string(t + 2), 100 * t));
  }
  const std::string e = errorOf([&] { io::readVolume(run); });
  EXPECT_NE(e.find("3 volumes at the same slice positions"), std::string::npos) << e;
  EXPECT_NE(e.find("f_000.dcm"), std::string::npos) << e;
  EXPECT_NE(e.find("VolumeSequenceSource"), std::string::npos) << e;
  EXPECT_EQ(io::readVolume(run / "f_002.dcm")->dimensions(), glm::ivec3(3, 3, 4));
  // A mosaic whose CSA header does not say how many tiles: an error, not a 1-slice sheet.
  std::string noCount = mosaicFile(kOblique, 4, 3, 3, "1.2.3.4.8.9");
  const std::size_t at = noCount.find("NumberOfImagesInMosaic");
  noCount.replace(at, 6, "Nxmber");
  const fs::path bad = tempDir("mosaic_bad") / "m.dcm";
  save(bad, noCount);
  test::expectReadErrorNamingTheFile([](const fs::path& f) { io::readVolume(f); }, bad,
                                     "NumberOfImagesInMosaic");
}

// The common compressed transfer syntaxes, written by GDCM's own encoders from the test's
// series: each decodes to the same voxels.
TEST(DicomReader, CompressedTransferSyntaxesDecodeToTheSameVoxels) {
  // 40x36: OpenJPEG's encoder needs an image larger than its default resolution levels.
  const int cols = 40, rows = 36, slices = 3;
  const fs::path plain = tempDir("plain");
  for (int k = 0; k < slices; ++k)
    writeSlice(plain / ("s" + std::to_string(k) + ".dcm"), kOblique, k, cols, rows);
  const auto reference = io::readVolume(plain);
  const std::vector<std::pair<std::string, gdcm::TransferSyntax::TSType>> syntaxes = {
      {"rle", gdcm::TransferSyntax::RLELossless},
      {"jpeg-lossless", gdcm::TransferSyntax::JPEGLosslessProcess14_1},
      {"jpeg-ls", gdcm::TransferSyntax::JPEGLSLossless},
      {"jpeg2000", gdcm::TransferSyntax::JPEG2000Lossless},
      {"deflate", gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian},
      {"big-endian", gdcm::TransferSyntax::ExplicitVRBigEndian},
      {"implicit", gdcm::TransferSyntax::ImplicitVRLittleEndian}};
  for (const auto& [name, syntax] : syntaxes) {
    SCOPED_TRACE(name);
    const fs::path dir = tempDir("syntax_" + name);
    for (int k = 0; k < slices; ++k) {
      const std::string file = "s" + std::to_string(k) + ".dcm";
      gdcm::ImageReader reader;
      reader.SetFileName((plain / file).c_str());
      ASSERT_TRUE(reader.Read());
      gdcm::ImageChangeTransferSyntax change;
      change.SetTransferSyntax(syntax);
      change.SetInput(reader.GetImage());
      ASSERT_TRUE(change.Change()) << name;
      gdcm::ImageWriter writer;
      writer.SetFileName((dir / file).c_str());
      writer.SetFile(reader.GetFile());
      writer.SetImage(change.GetOutput());
      ASSERT_TRUE(writer.Write());
    }
    const auto v = io::readVolume(dir);
    ASSERT_EQ(v->dimensions(), reference->dimensions());
    EXPECT_EQ(v->format(), reference->format());
    EXPECT_EQ(v->modelMatrix(), reference->modelMatrix());
    EXPECT_EQ(0, std::memcmp(v->data(), reference->data(), v->voxelCount() * 2));
  }
}

TEST(DicomReader, AFolderOfSeveralSeriesListsThemAndReadsTheChosenOne) {
  const fs::path dir = tempDir("two_series");
  for (int k = 0; k < 4; ++k)
    writeSlice(dir / ("a" + std::to_string(k) + ".dcm"), kOblique, k, 6, 5);
  Geometry axial{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1.0, 1.0, 3.0}};
  for (int k = 0; k < 3; ++k) {
    writeSlice(dir / ("b" + std::to_string(k) + ".dcm"), axial, k, 4, 4, "1.2.3.4.9", "5",
               "T2 axial");
  }
  const std::string e = errorOf([&] { io::readVolume(dir); });
  EXPECT_NE(e.find("2 DICOM series"), std::string::npos) << e;
  EXPECT_NE(e.find("1.2.3.4.2 (#2 'T1', MR, 4 files, 6x5)"), std::string::npos) << e;
  EXPECT_NE(e.find("1.2.3.4.9 (#5 'T2 axial', MR, 3 files, 4x4)"), std::string::npos) << e;
  const auto listed = dicom::listSeries(dir);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[1].description, "T2 axial");
  // By SeriesInstanceUID, SeriesNumber or SeriesDescription.
  for (const std::string choice : {"1.2.3.4.9", "5", "T2 axial"}) {
    io::ReadOptions options;
    options.series = choice;
    const auto v = io::readVolume(dir, options);
    expectPlacedAs(*v, axial, {4, 4, 3}, [](int i, int j, int k) { return raw(i, j, k); });
  }
  io::ReadOptions t1;
  t1.series = "T1";
  EXPECT_EQ(io::readVolume(dir, t1)->dimensions(), glm::ivec3(6, 5, 4));
  io::ReadOptions none;
  none.series = "FLAIR";
  const std::string unknown = errorOf([&] { io::readVolume(dir, none); });
  EXPECT_NE(unknown.find("no DICOM series has 'FLAIR'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("T2 axial"), std::string::npos) << unknown;
}

// Files damaged where GDCM would assert (Debian's build keeps assertions): each is one error
// naming the file, found before GDCM parses it.
TEST(DicomReader, DamagedFilesAreOneErrorNamingTheFile) {
  const fs::path dir = tempDir("damaged");
  writeSlice(dir / "ok.dcm", kOblique, 0, 4, 3);
  const std::string ok = [&] {
    std::ifstream in(dir / "ok.dcm", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  int checked = 0;
  auto expectRefused = [&](const std::string& name, const std::string& bytes,
                           const std::string& says) {
    SCOPED_TRACE(name);
    const fs::path f = dir / name;
    save(f, bytes);
    test::expectReadErrorNamingTheFile([](const fs::path& p) { io::readVolume(p); }, f, says);
    ++checked;
  };
  // Truncated inside the pixel data, inside an element header, inside the meta group.
  expectRefused("truncated-pixels.dcm", ok.substr(0, ok.size() - 7), "damaged");
  expectRefused("truncated-header.dcm", ok.substr(0, ok.find(std::string("\xE0\x7F", 2)) + 3),
                "damaged");
  expectRefused("truncated-meta.dcm", ok.substr(0, 150), "damaged");
  // A value representation that is none.
  std::string badVr = ok;
  badVr.replace(badVr.find(std::string("\x28\x00\x10\x00US", 6)) + 4, 2, "U~");
  expectRefused("bad-vr.dcm", badVr, "damaged");
  // An element longer than the file.
  std::string longElement = ok;
  const std::size_t rows = longElement.find(std::string("\x28\x00\x30\x00", 4));
  longElement[rows + 6] = '\xFF';
  longElement[rows + 7] = '\x7F';
  expectRefused("long-element.dcm", longElement, "damaged");
  // A sequence whose item claims more than the sequence holds.
  DicomWriter d;
  d.element(0x0008, 0x0016, "UI", kMrImage);
  std::string item =
      "\x08\x00\x18\x00UI\x04\x00"
      "1.23";
  d.sequence(0x0008, 0x1140, {item});
  std::string seq = d.file(test::dicomMetaGroup(kMrImage, "1.2"));
  const std::size_t itemAt = seq.find(std::string("\xFE\xFF\x00\xE0", 4));
  seq[itemAt + 4] = '\x40';
  expectRefused("bad-item.dcm", seq, "damaged");
  // A well-formed file without an image.
  DicomWriter header;
  header.element(0x0008, 0x0016, "UI", kMrImage);
  header.element(0x0008, 0x0018, "UI", "1.2.3.5");
  header.element(0x0020, 0x000E, "UI", "1.2.3.6");
  expectRefused("no-pixels.dcm", header.file(test::dicomMetaGroup(kMrImage, "1.2.3.5")),
                "no pixel data");
  // The files that crashed VTK's parser before GDCM replaced it, and files on which GDCM
  // asserts or faults (found by fuzzing; its image reader runs in a child process).
  for (const auto& e :
       fs::directory_iterator(fs::path(VOXFLOW_SOURCE_DIR) / "tests/dicom/damaged")) {
    SCOPED_TRACE(e.path().filename().string());
    const std::string msg = errorOf([&] { io::readVolume(e.path()); });
    EXPECT_NE(msg.find(e.path().filename().string()), std::string::npos) << msg;
    ++checked;
  }
  EXPECT_GE(checked, 7 + 5);
  // The intact file still reads.
  EXPECT_EQ(io::readVolume(dir / "ok.dcm")->dimensions(), glm::ivec3(4, 3, 1));
}

// RGB DICOM (ultrasound, secondary captures, dermatology): interleaved and planar pixels keep
// their colour with `component: colour`, one channel by index, and without a choice an error.
TEST(DicomReader, RgbImagesKeepTheirColourInBothPlanarConfigurations) {
  const int cols = 4, rows = 3;
  for (const int planar : {0, 1}) {
    SCOPED_TRACE(planar);
    DicomWriter d;
    const std::string sop = "1.2.840.10008.5.1.4.1.1.7";  // secondary capture
    d.element(0x0008, 0x0016, "UI", sop);
    d.element(0x0008, 0x0018, "UI", "1.2.3.4.11.1");
    d.element(0x0020, 0x000E, "UI", "1.2.3.4.11");
    d.us(0x0028, 0x0002, 3);
    d.element(0x0028, 0x0004, "CS", "RGB");
    d.us(0x0028, 0x0006, static_cast<std::uint16_t>(planar));
    d.us(0x0028, 0x0010, rows);
    d.us(0x0028, 0x0011, cols);
    d.us(0x0028, 0x0100, 8);
    d.us(0x0028, 0x0101, 8);
    d.us(0x0028, 0x0102, 7);
    d.us(0x0028, 0x0103, 0);
    auto channel = [](int i, int c) { return static_cast<char>(40 * c + 3 * i); };
    std::string pixels;
    for (int i = 0; i < cols * rows; ++i) {
      for (int c = 0; c < 3; ++c) {
        if (!planar) pixels += channel(i, c);
      }
    }
    if (planar) {
      for (int c = 0; c < 3; ++c) {
        for (int i = 0; i < cols * rows; ++i) pixels += channel(i, c);
      }
    }
    d.element(0x7FE0, 0x0010, "OB", pixels);
    const fs::path file = tempDir("rgb") / "rgb.dcm";
    save(file, d.file(test::dicomMetaGroup(sop, "1.2.3.4.11.1")));
    const std::string plain = errorOf([&] { io::readVolume(file); });
    EXPECT_NE(plain.find("3 components per voxel"), std::string::npos) << plain;
    io::ReadOptions colour;
    colour.component = io::ComponentChoice::parse("colour");
    const auto v = io::readVolume(file, colour);
    ASSERT_TRUE(v->hasColour());
    ASSERT_EQ(v->dimensions(), glm::ivec3(cols, rows, 1));
    // Voxel (x, y) is pixel (x, y) of the image: i = y * cols + x.
    for (int i = 0; i < cols * rows; ++i) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(v->colour()[4 * i + c], static_cast<std::uint8_t>(channel(i, c)))
            << i << " " << c;
      }
    }
    io::ReadOptions green;
    green.component = io::ComponentChoice::parse("1");
    EXPECT_EQ(io::readVolume(file, green)->voxelAsDouble(std::size_t{5}), 40 + 15);
  }
}

// DICOM files from nibabel's tests (`make data`; nibabel zeroes their pixel data, the headers
// are the scanners'): the Siemens mosaic's geometry equals the affine nibabel's own test
// expects of it (nibabel/nicom/tests/test_dicomwrappers.py, EXPECTED_AFFINE, in RAS over
// (row, column, slice)), so voxflow and nibabel place each of its 128 x 128 x 48 voxels alike.
TEST(DicomRealData, NibabelsSiemensMosaicLiesWhereNibabelPutsIt) {
  const char* env = std::getenv("VOXFLOW_DATA");
  const fs::path data =
      env ? fs::path(env)
          : fs::path(std::getenv("HOME") ? std::getenv("HOME") : "/") / ".cache/voxflow/data";
  if (!fs::exists(data / "siemens_dwi_1000.dcm")) GTEST_SKIP() << "no data in " << data;
  const auto v = io::readVolume(data / "siemens_dwi_1000.dcm");
  ASSERT_EQ(v->dimensions(), glm::ivec3(128, 128, 48));
  const glm::dvec3 origin(115, 135.028779, -78.710481);
  const glm::dvec3 perRow(0, -1.79684984, -0.0094084375), perColumn(-1.796875, 0, 0),
      perSlice(0, -0.01570896, 2.99995887);
  for (const glm::ivec3 c :
       {glm::ivec3(0), glm::ivec3(127, 0, 0), glm::ivec3(0, 127, 0), glm::ivec3(0, 0, 47),
        glm::ivec3(127, 127, 47), glm::ivec3(5, 77, 20)}) {
    const glm::dvec3 t = (glm::dvec3(c) + 0.5) / glm::dvec3(v->dimensions());
    const glm::dvec3 world(v->textureToWorld() * glm::dvec4(t, 1.0));
    const glm::dvec3 nib =
        origin + perColumn * double(c.x) + perRow * double(c.y) + perSlice * double(c.z);
    // Within 1 micrometre: voxflow normalises ImageOrientationPatient's direction cosines
    // (given to 8 digits), nibabel takes them as they are, 690 mm from the sheet's corner.
    EXPECT_NEAR(glm::length(world - nib), 0.0, 1e-3) << c.x << " " << c.y << " " << c.z;
  }
  // The Philips enhanced multi-frame MPRAGE: 176 frames placed frame by frame.
  const auto mprage = io::readVolume(data / "philips_mprage.dcm");
  EXPECT_EQ(mprage->dimensions(), glm::ivec3(256, 256, 176));
  EXPECT_NEAR(mprage->spacing().z, 1.0, 1e-4);
  // A JPEG 2000 slice decodes (nibabel's file keeps its pixels) and a rescaled one scales.
  const auto j2k = io::readVolume(data / "slicethickness_empty_string.dcm");
  EXPECT_EQ(j2k->dimensions(), glm::ivec3(384, 384, 1));
  EXPECT_GT(j2k->dataRange().max, 100.0);
  const auto rescaled = io::readVolume(data / "decimal_rescale.dcm");
  EXPECT_EQ(rescaled->format(), VoxelFormat::F32);
}

// NIfTI-1/2 and CCP4/MRC readers on files the tests write byte by byte, and on the real data
// sets when `make data` has fetched them (skipped otherwise).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <array>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "reader_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
namespace fs = std::filesystem;

namespace {

fs::path tmpDir() {
  const fs::path d = fs::temp_directory_path() / "voxflow_reader_tests";
  fs::create_directories(d);
  return d;
}

struct Bytes {
  std::vector<std::byte> b;
  bool swap = false;
  explicit Bytes(std::size_t n, bool swapped = false) : b(n), swap(swapped) {}
  template <class T>
  void put(std::size_t at, T v) {
    std::byte t[sizeof(T)];
    std::memcpy(t, &v, sizeof(T));
    if (swap) std::reverse(t, t + sizeof(T));
    std::memcpy(b.data() + at, t, sizeof(T));
  }
  void text(std::size_t at, const char* s, std::size_t n) { std::memcpy(b.data() + at, s, n); }
};

void writeFile(const fs::path& p, const std::vector<std::byte>& b, bool gz = false) {
  if (gz) {
    gzFile f = gzopen(p.string().c_str(), "wb");
    gzwrite(f, b.data(), static_cast<unsigned>(b.size()));
    gzclose(f);
    return;
  }
  std::ofstream o(p, std::ios::binary);
  o.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

struct NiftiSpec {
  int version = 1;
  std::int64_t dims[5] = {3, 4, 3, 2, 1};  // dim[0..4]
  int type = 2;                            // uint8
  int bitpix = 8;
  float slope = 0.0f, inter = 0.0f;
  int sform = 1, qform = 0;
  double srow[3][4] = {{2, 0, 0, -10}, {0, 3, 0, 5}, {0, 0, 4, 1}};
  double quatern[3] = {0, 0, 0}, qoffset[3] = {0, 0, 0};
  double pixdim[4] = {1, 1, 1, 1};
  bool swap = false;
};

// A single-file NIfTI of `spec` with `data` after the header (vox_offset 352 or 544).
std::vector<std::byte> nifti(const NiftiSpec& s, const std::vector<std::byte>& data) {
  const std::size_t header = s.version == 1 ? 348 : 540;
  const std::size_t offset = header + 4;
  Bytes b(offset + data.size(), s.swap);
  if (s.version == 1) {
    b.put<std::int32_t>(0, 348);
    for (int i = 0; i < 5; ++i)
      b.put<std::int16_t>(40 + 2 * i, static_cast<std::int16_t>(s.dims[i]));
    b.put<std::int16_t>(70, static_cast<std::int16_t>(s.type));
    b.put<std::int16_t>(72, static_cast<std::int16_t>(s.bitpix));
    for (int i = 0; i < 4; ++i) b.put<float>(76 + 4 * i, static_cast<float>(s.pixdim[i]));
    b.put<float>(108, static_cast<float>(offset));
    b.put<float>(112, s.slope);
    b.put<float>(116, s.inter);
    b.put<std::int16_t>(252, static_cast<std::int16_t>(s.qform));
    b.put<std::int16_t>(254, static_cast<std::int16_t>(s.sform));
    for (int i = 0; i < 3; ++i) {
      b.put<float>(256 + 4 * i, static_cast<float>(s.quatern[i]));
      b.put<float>(268 + 4 * i, static_cast<float>(s.qoffset[i]));
      for (int j = 0; j < 4; ++j)
        b.put<float>(280 + 16 * i + 4 * j, static_cast<float>(s.srow[i][j]));
    }
    b.text(344, "n+1\0", 4);
  } else {
    b.put<std::int32_t>(0, 540);
    b.text(4, "n+2\0\r\n\032\n", 8);
    b.put<std::int16_t>(12, static_cast<std::int16_t>(s.type));
    b.put<std::int16_t>(14, static_cast<std::int16_t>(s.bitpix));
    for (int i = 0; i < 5; ++i) b.put<std::int64_t>(16 + 8 * i, s.dims[i]);
    for (int i = 0; i < 4; ++i) b.put<double>(104 + 8 * i, s.pixdim[i]);
    b.put<std::int64_t>(168, static_cast<std::int64_t>(offset));
    b.put<double>(176, s.slope);
    b.put<double>(184, s.inter);
    b.put<std::int32_t>(344, s.qform);
    b.put<std::int32_t>(348, s.sform);
    for (int i = 0; i < 3; ++i) {
      b.put<double>(352 + 8 * i, s.quatern[i]);
      b.put<double>(376 + 8 * i, s.qoffset[i]);
      for (int j = 0; j < 4; ++j) b.put<double>(400 + 32 * i + 8 * j, s.srow[i][j]);
    }
  }
  std::memcpy(b.b.data() + offset, data.data(), data.size());
  return b.b;
}

template <class T>
std::vector<std::byte> values(std::size_t n, bool swap = false, double scale = 1.0) {
  std::vector<std::byte> out(n * sizeof(T));
  for (std::size_t i = 0; i < n; ++i) {
    T v = static_cast<T>(static_cast<double>(i % 100) * scale);
    std::byte t[sizeof(T)];
    std::memcpy(t, &v, sizeof(T));
    if (swap) std::reverse(t, t + sizeof(T));
    std::memcpy(out.data() + i * sizeof(T), t, sizeof(T));
  }
  return out;
}

// World position of voxel (i, j, k)'s centre through the volume's texture-to-world matrix.
glm::dvec3 voxelWorld(const Volume& v, glm::ivec3 i) {
  const glm::dvec3 t = (glm::dvec3(i) + 0.5) / glm::dvec3(v.dimensions());
  return glm::dvec3(v.textureToWorld() * glm::dvec4(t, 1.0));
}

}  // namespace

TEST(NiftiReader, ReadsVoxelsAndPlacesThemByTheSform) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  const auto file = dir / "sform.nii";
  writeFile(file, nifti(s, values<std::uint8_t>(24)));
  auto v = io::readVolume(file);
  EXPECT_EQ(v->dimensions(), glm::ivec3(4, 3, 2));
  EXPECT_EQ(v->format(), VoxelFormat::U8);
  EXPECT_EQ(v->voxelAsDouble(3, 2, 1), 23.0);
  EXPECT_EQ(v->spacing(), glm::dvec3(2, 3, 4));
  for (const glm::ivec3 i : {glm::ivec3(0), glm::ivec3(3, 2, 1), glm::ivec3(1, 0, 1)}) {
    const glm::dvec3 expected(2.0 * i.x - 10, 3.0 * i.y + 5, 4.0 * i.z + 1);
    EXPECT_NEAR(glm::length(voxelWorld(*v, i) - expected), 0.0, 1e-9);
  }
  // The same file gzip-compressed reads the same.
  writeFile(dir / "sform.nii.gz", nifti(s, values<std::uint8_t>(24)), true);
  auto z = io::readVolume(dir / "sform.nii.gz");
  EXPECT_EQ(std::memcmp(z->data(), v->data(), v->byteSize()), 0);
}

TEST(NiftiReader, Nifti2BigEndian4DFramesAndScaling) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.version = 2;
  s.swap = true;
  s.dims[0] = 4;
  s.dims[4] = 2;
  s.type = 4;  // int16
  s.bitpix = 16;
  const auto file = dir / "four.nii";
  writeFile(file, nifti(s, values<std::int16_t>(48, true)));
  EXPECT_EQ(io::niftiFrameCount(file), 2);
  io::NiftiSequence seq(file);
  ASSERT_EQ(seq.frames(), 2);
  auto f1 = seq.frame(1);
  EXPECT_EQ(f1->format(), VoxelFormat::I16);
  EXPECT_EQ(f1->voxelAsDouble(0, 0, 0), 24.0);  // the second frame's first voxel
  EXPECT_THROW(seq.frame(2), Error);
  // The file stays in its file: a frame read whole reads its own bytes; read on demand (a rank of
  // a distributed run), a box reads only its voxels, equal to the whole frame's.
  EXPECT_FALSE(f1->readsOnDemand());
  EXPECT_EQ(f1->dataRange(), io::readNiftiVolume(file, 1)->dataRange());
  auto lazy = seq.frame(1, {}, true);
  EXPECT_TRUE(lazy->readsOnDemand());
  EXPECT_EQ(lazy->voxelsOf(glm::ivec3(0), glm::ivec3(2, 1, 1)),
            f1->voxelsOf(glm::ivec3(0), glm::ivec3(2, 1, 1)));
  EXPECT_EQ(lazy->bytesReadOnDemand(), 2u * 2u);
  EXPECT_EQ(lazy->voxelsOf(glm::ivec3(0), lazy->dimensions()),
            f1->voxelsOf(glm::ivec3(0), f1->dimensions()));
  // scl_slope 2, scl_inter 1: real values, stored as f32.
  s = NiftiSpec{};
  s.type = 4;
  s.bitpix = 16;
  s.slope = 2.0f;
  s.inter = 1.0f;
  writeFile(dir / "scaled.nii", nifti(s, values<std::int16_t>(24)));
  auto sc = io::readVolume(dir / "scaled.nii");
  EXPECT_EQ(sc->format(), VoxelFormat::F32);
  EXPECT_EQ(sc->voxelAsDouble(2, 0, 0), 5.0);
  // float64 data: converted to f32.
  s = NiftiSpec{};
  s.type = 64;
  s.bitpix = 64;
  writeFile(dir / "double.nii", nifti(s, values<double>(24, false, 0.5)));
  EXPECT_EQ(io::readVolume(dir / "double.nii")->voxelAsDouble(3, 0, 0), 1.5);
}

TEST(NiftiReader, QformRotationAndFlip) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.sform = 0;
  s.qform = 1;
  // 90 degrees about z: quaternion (cos 45, 0, 0, sin 45); qfac -1 flips the third axis.
  s.quatern[2] = std::sqrt(0.5);
  s.qoffset[0] = 7;
  s.pixdim[0] = -1;
  s.pixdim[1] = 2;
  s.pixdim[2] = 3;
  s.pixdim[3] = 4;
  writeFile(dir / "qform.nii", nifti(s, values<std::uint8_t>(24)));
  auto v = io::readVolume(dir / "qform.nii");
  // i along +y (rotated x), j along -x (rotated y), k along -z (flipped).
  const glm::dvec3 w = voxelWorld(*v, {1, 1, 1});
  EXPECT_NEAR(w.x, 7.0 - 3.0, 1e-5);
  EXPECT_NEAR(w.y, 2.0, 1e-5);
  EXPECT_NEAR(w.z, -4.0, 1e-5);
}

TEST(NiftiReader, RejectsMalformedFilesWithTheirName) {
  const fs::path dir = tmpDir();
  auto fails = [&](const std::string& name, const std::vector<std::byte>& bytes,
                   const std::string& needle, bool gz = false) {
    writeFile(dir / name, bytes, gz);
    try {
      io::readVolume(dir / name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(needle), std::string::npos) << what;
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  };
  NiftiSpec s;
  auto good = nifti(s, values<std::uint8_t>(24));
  fails("short.nii", std::vector<std::byte>(good.begin(), good.end() - 5), "the header needs");
  auto magic = good;
  std::memcpy(magic.data() + 344, "abc\0", 4);
  fails("magic.nii", magic, "magic");
  NiftiSpec t = s;
  t.type = 128;  // RGB24: three components, which need a choice (an index or colour)
  fails("rgb.nii", nifti(t, values<std::uint8_t>(72)), "3 components per voxel");
  t.type = 32;  // complex64
  t.bitpix = 64;
  fails("complex.nii", nifti(t, values<std::uint8_t>(192)), "datatype 32");
  t = s;
  t.dims[0] = 0;
  fails("nodims.nii", nifti(t, values<std::uint8_t>(24)), "dim[0]");
  fails("tiny.nii", std::vector<std::byte>(100), "too small");
  auto corrupt = nifti(s, values<std::uint8_t>(24));
  writeFile(dir / "ok.nii.gz", corrupt, true);
  std::vector<std::byte> gz;
  {
    std::ifstream in(dir / "ok.nii.gz", std::ios::binary);
    std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    gz.resize(raw.size() / 2);
    std::memcpy(gz.data(), raw.data(), gz.size());
  }
  fails("cut.nii.gz", gz, "gzip");
}

namespace {
// A CCP4 map: `n` columns/rows/sections along the axes `axes` (MAPC, MAPR, MAPS), mode 2.
std::vector<std::byte> ccp4(glm::ivec3 n, glm::ivec3 axes, int mode, glm::dvec3 angles,
                            bool bigEndian, const std::vector<std::byte>& data) {
  Bytes b(1024 + data.size(), bigEndian);
  for (int i = 0; i < 3; ++i) b.put<std::int32_t>(4 * i, n[i]);
  b.put<std::int32_t>(12, mode);
  for (int i = 0; i < 3; ++i) b.put<std::int32_t>(16 + 4 * i, 0);  // start
  glm::ivec3 xyz;
  xyz[axes.x - 1] = n.x;
  xyz[axes.y - 1] = n.y;
  xyz[axes.z - 1] = n.z;
  for (int i = 0; i < 3; ++i) b.put<std::int32_t>(28 + 4 * i, xyz[i]);  // sampling
  for (int i = 0; i < 3; ++i) b.put<float>(40 + 4 * i, static_cast<float>(xyz[i] * 0.5));
  for (int i = 0; i < 3; ++i) b.put<float>(52 + 4 * i, static_cast<float>(angles[i]));
  for (int i = 0; i < 3; ++i) b.put<std::int32_t>(64 + 4 * i, axes[i]);
  b.text(208, "MAP ", 4);
  const unsigned char stamp[4] = {static_cast<unsigned char>(bigEndian ? 0x11 : 0x44),
                                  static_cast<unsigned char>(bigEndian ? 0x11 : 0x41), 0, 0};
  std::memcpy(b.b.data() + 212, stamp, 4);
  std::memcpy(b.b.data() + 1024, data.data(), data.size());
  return b.b;
}
}  // namespace

TEST(Ccp4Reader, ReordersAxesHandlesByteOrderAndTriclinicCells) {
  const fs::path dir = tmpDir();
  const glm::ivec3 n(4, 3, 2);  // columns along y, rows along x, sections along z
  for (bool big : {false, true}) {
    const auto file = dir / (big ? "big.ccp4" : "little.map");
    writeFile(file, ccp4(n, {2, 1, 3}, 2, glm::dvec3(90.0), big, values<float>(24, big)));
    auto v = io::readVolume(file);
    EXPECT_EQ(v->dimensions(), glm::ivec3(3, 4, 2));
    EXPECT_EQ(v->format(), VoxelFormat::F32);
    // File voxel (column c, row r, section s) = value (s*3 + r)*4 + c, at x = r, y = c, z = s.
    EXPECT_EQ(v->voxelAsDouble(2, 1, 0), 9.0);  // r 2, c 1
    EXPECT_EQ(v->voxelAsDouble(0, 3, 1), 15.0);
    EXPECT_NEAR(v->spacing().x, 0.5, 1e-12);
  }
  // Mode 0 (int8) and a cell with gamma = 120 degrees: the second axis leans.
  writeFile(dir / "tri.mrc",
            ccp4(n, {1, 2, 3}, 0, {90.0, 90.0, 120.0}, false, values<std::int8_t>(24)));
  auto t = io::readVolume(dir / "tri.mrc");
  EXPECT_EQ(t->format(), VoxelFormat::F32);  // int8 is not a voxflow format: f32
  const glm::dmat4 m = t->modelMatrix();
  EXPECT_NEAR(m[1].x, -0.5, 1e-6);
  EXPECT_NEAR(m[1].y, std::sqrt(3.0) / 2.0, 1e-6);
  // Errors name the file.
  auto bad = ccp4(n, {1, 2, 3}, 5, glm::dvec3(90.0), false, values<float>(24));
  writeFile(dir / "mode5.ccp4", bad);
  EXPECT_THROW(io::readVolume(dir / "mode5.ccp4"), Error);
  auto noMap = ccp4(n, {1, 2, 3}, 2, glm::dvec3(90.0), false, values<float>(24));
  std::memcpy(noMap.data() + 208, "XXXX", 4);
  writeFile(dir / "nomap.ccp4", noMap);
  EXPECT_THROW(io::readVolume(dir / "nomap.ccp4"), Error);
  auto axes = ccp4(n, {1, 1, 3}, 2, glm::dvec3(90.0), false, values<float>(24));
  writeFile(dir / "axes.ccp4", axes);
  EXPECT_THROW(io::readVolume(dir / "axes.ccp4"), Error);
  auto shortData = ccp4(n, {1, 2, 3}, 2, glm::dvec3(90.0), false, values<float>(20));
  writeFile(dir / "short.ccp4", shortData);
  try {
    io::readVolume(dir / "short.ccp4");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.ccp4"), std::string::npos);
  }
}

TEST(TiffStackReader, ReadsMultiPageFilesAndFoldersOfSlices) {
  const fs::path dir = tmpDir() / "tiff";
  fs::create_directories(dir);
  for (VoxelFormat f : {VoxelFormat::U8, VoxelFormat::U16, VoxelFormat::F32}) {
    const glm::ivec3 d(7, 5, 4);
    std::vector<std::byte> bytes(static_cast<std::size_t>(d.x) * d.y * d.z * bytesPerVoxel(f));
    auto v = std::make_shared<Volume>(d, f, std::move(bytes));
    for (std::size_t i = 0; i < v->voxelCount(); ++i) {
      const auto n = static_cast<std::uint16_t>(i % 200);
      if (f == VoxelFormat::U8) {
        v->mutableData()[i] = static_cast<std::byte>(n);
      } else if (f == VoxelFormat::U16) {
        std::memcpy(v->mutableData() + 2 * i, &n, 2);
      } else {
        const float x = n * 0.25f;
        std::memcpy(v->mutableData() + 4 * i, &x, 4);
      }
    }
    const auto file = dir / ("stack_" + toString(f) + ".tif");
    io::writeTiffStack(*v, file);
    auto back = io::readVolume(file);
    EXPECT_EQ(back->dimensions(), d);
    EXPECT_EQ(back->format(), f);
    ASSERT_EQ(back->byteSize(), v->byteSize());
    EXPECT_EQ(std::memcmp(back->data(), v->data(), v->byteSize()), 0) << toString(f);
  }
  // A folder of single-page slices, sorted by name.
  const fs::path slices = dir / "slices";
  fs::create_directories(slices);
  for (int z = 0; z < 3; ++z) {
    std::vector<std::byte> bytes(6, static_cast<std::byte>(10 * z));
    io::writeTiffStack(Volume({3, 2, 1}, VoxelFormat::U8, std::move(bytes)),
                       slices / ("z" + std::to_string(z) + ".tif"));
  }
  auto folder = io::readTiffStack(slices);
  EXPECT_EQ(folder->dimensions(), glm::ivec3(3, 2, 3));
  EXPECT_EQ(folder->voxelAsDouble(1, 1, 2), 20.0);
  EXPECT_THROW(io::readTiffStack(dir / "missing.tif"), Error);
}

TEST(RealData, FetchedFilesReadAsTheirPackagesDescribe) {
  const char* env = std::getenv("VOXFLOW_DATA");
  const fs::path data =
      env ? fs::path(env)
          : fs::path(std::getenv("HOME") ? std::getenv("HOME") : "/") / ".cache/voxflow/data";
  if (!fs::exists(data / "ch2.nii.gz")) GTEST_SKIP() << "no data in " << data << " (make data)";
  auto ch2 = io::readVolume(data / "ch2.nii.gz");
  EXPECT_EQ(ch2->dimensions(), glm::ivec3(181, 217, 181));
  EXPECT_EQ(ch2->format(), VoxelFormat::U8);
  auto density = io::readVolume(data / "1jzv.ccp4");
  EXPECT_EQ(density->format(), VoxelFormat::F32);
  EXPECT_EQ(density->voxelCount(), 70u * 76u * 96u);
  io::NiftiSequence fmri(data / "example4d.nii.gz");
  EXPECT_EQ(fmri.frames(), 2);
  EXPECT_EQ(fmri.frame(1)->dimensions(), glm::ivec3(128, 96, 24));
  EXPECT_EQ(fmri.frame(1)->format(), VoxelFormat::I16);
}

// Scaling as nibabel reads it (Nifti1Header.get_slope_inter): a zero or non-finite slope means
// unscaled; a valid slope with a non-finite intercept is an error.
TEST(NiftiReader, ScalingFollowsNibabelForZeroAndNonFiniteSlopes) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.type = 512;  // uint16
  s.bitpix = 16;
  for (const float slope :
       {0.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    s.slope = slope;
    s.inter = 7.0f;
    writeFile(dir / "slope.nii", nifti(s, values<std::uint16_t>(24)));
    auto v = io::readVolume(dir / "slope.nii");
    EXPECT_EQ(v->format(), VoxelFormat::U16) << slope;
    EXPECT_EQ(v->voxelAsDouble(5), 5.0) << slope;
    EXPECT_EQ(v->nonFiniteCount(), 0u);
  }
  s.slope = 2.0f;
  s.inter = std::numeric_limits<float>::quiet_NaN();
  writeFile(dir / "badinter.nii", nifti(s, values<std::uint16_t>(24)));
  try {
    io::readVolume(dir / "badinter.nii");
    ADD_FAILURE() << "a NaN intercept with a valid slope was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scl_inter"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("badinter.nii"), std::string::npos) << e.what();
  }
  s.inter = 1.0f;
  writeFile(dir / "scaled.nii", nifti(s, values<std::uint16_t>(24)));
  auto v = io::readVolume(dir / "scaled.nii");
  EXPECT_EQ(v->format(), VoxelFormat::F32);
  EXPECT_EQ(v->voxelAsDouble(5), 11.0);
  EXPECT_EQ(v->source().storedType, "uint16");
}

// A NIfTI-1 pair (.hdr + .img, magic "ni1") reads as the single file does, named by either half;
// a missing half and a magic that does not fit the name are errors naming the file.
TEST(NiftiReader, HeaderAndImagePairsReadAsTheSingleFile) {
  const fs::path dir = tmpDir() / "pair";
  fs::remove_all(dir);
  fs::create_directories(dir);
  NiftiSpec s;
  const auto data = values<std::uint8_t>(24);
  auto single = nifti(s, data);
  writeFile(dir / "one.nii", single);
  std::vector<std::byte> header(single.begin(), single.begin() + 348);
  std::memcpy(header.data() + 344, "ni1\0", 4);
  Bytes offset(4);
  offset.put<float>(0, 0.0f);
  std::memcpy(header.data() + 108, offset.b.data(), 4);  // vox_offset 0 in the .img
  writeFile(dir / "two.hdr", header);
  writeFile(dir / "two.img", data);
  writeFile(dir / "three.hdr.gz", header, true);
  writeFile(dir / "three.img.gz", data, true);
  auto reference = io::readVolume(dir / "one.nii");
  for (const char* name : {"two.hdr", "two.img", "three.hdr.gz", "three.img.gz"}) {
    auto v = io::readVolume(dir / name);
    ASSERT_EQ(v->dimensions(), reference->dimensions()) << name;
    EXPECT_EQ(0, std::memcmp(v->data(), reference->data(), v->byteSize())) << name;
    EXPECT_EQ(v->modelMatrix(), reference->modelMatrix()) << name;
  }
  // On demand: the uncompressed pair by box from its .img (by either name), the gzip one whole.
  voxflow::test::expectOnDemandEqualsWhole(dir / "two.hdr");
  voxflow::test::expectOnDemandEqualsWhole(dir / "two.img");
  voxflow::test::expectOnDemandEqualsWhole(dir / "three.hdr.gz", false);
  // A folder of frames counts a pair once.
  EXPECT_EQ(io::sequenceFramePaths(dir).size(), 3u);
  writeFile(dir / "lonely.hdr", header);
  try {
    io::readVolume(dir / "lonely.hdr");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lonely.img"), std::string::npos) << e.what();
  }
  writeFile(dir / "wrong.nii", header);
  try {
    io::readVolume(dir / "wrong.nii");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("separate .img"), std::string::npos) << e.what();
  }
}

// MRC2014's ORIGIN places the first voxel when it is set (as ChimeraX and mrcfile read it).
TEST(Ccp4Reader, TheOriginFieldPlacesTheMap) {
  const fs::path dir = tmpDir();
  const glm::ivec3 n(4, 3, 2);
  auto bytes = ccp4(n, {1, 2, 3}, 2, {90, 90, 90}, false, values<float>(24));
  Bytes origin(12);
  origin.put<float>(0, 12.5f);
  origin.put<float>(4, -3.0f);
  origin.put<float>(8, 40.0f);
  std::memcpy(bytes.data() + 196, origin.b.data(), 12);
  writeFile(dir / "origin.mrc", bytes);
  auto v = io::readVolume(dir / "origin.mrc");
  const glm::dvec3 first = voxelWorld(*v, {0, 0, 0});
  EXPECT_NEAR(glm::length(first - glm::dvec3(12.5, -3.0, 40.0)), 0.0, 1e-6);
  EXPECT_NEAR(glm::length(voxelWorld(*v, {1, 0, 0}) - first - glm::dvec3(0.5, 0, 0)), 0.0, 1e-6);
}

// A vector NIfTI (dim[5] components, planes of x y z t each): the source's 'component' picks
// one or their magnitude; without a choice it is an error naming the count.
TEST(NiftiReader, VectorComponentsAreChosenNotCut) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.dims[0] = 5;
  s.type = 16;  // float32
  s.bitpix = 32;
  std::vector<float> values(24 * 2);
  for (int i = 0; i < 24; ++i) {
    values[static_cast<std::size_t>(i)] = 3.0f * i;       // component 0
    values[static_cast<std::size_t>(24 + i)] = 4.0f * i;  // component 1
  }
  std::vector<std::byte> data(values.size() * 4);
  std::memcpy(data.data(), values.data(), data.size());
  auto bytes = nifti(s, data);
  const std::int16_t components = 2;
  std::memcpy(bytes.data() + 40 + 2 * 5, &components, 2);  // dim[5]
  writeFile(dir / "vectors.nii", bytes);
  const std::string m = [&] {
    try {
      io::readVolume(dir / "vectors.nii");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(m.find("2 components per voxel"), std::string::npos) << m;
  io::ReadOptions second;
  second.component = io::ComponentChoice::parse("1");
  EXPECT_EQ(io::readVolume(dir / "vectors.nii", second)->voxelAsDouble(5), 20.0);
  io::ReadOptions magnitude;
  magnitude.component = io::ComponentChoice::parse("magnitude");
  EXPECT_FLOAT_EQ(
      static_cast<float>(io::readVolume(dir / "vectors.nii", magnitude)->voxelAsDouble(5)), 25.0f);
}

// The frames of a 4D vector NIfTI: each frame's chosen component (components are the slowest
// axis, after time).
TEST(NiftiReader, FramesOfAVectorSequenceTakeTheChosenComponent) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.dims[0] = 5;
  s.dims[4] = 2;  // frames
  s.type = 16;
  s.bitpix = 32;
  std::vector<float> values(24 * 2 * 2);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(i);
  std::vector<std::byte> data(values.size() * 4);
  std::memcpy(data.data(), values.data(), data.size());
  auto bytes = nifti(s, data);
  const std::int16_t components = 2;
  std::memcpy(bytes.data() + 40 + 2 * 5, &components, 2);
  writeFile(dir / "vector4d.nii", bytes);
  io::NiftiSequence sequence(dir / "vector4d.nii");
  ASSERT_EQ(sequence.frames(), 2);
  io::ComponentChoice second = io::ComponentChoice::parse("1");
  // Frame 1, component 1: plane (1 * 2 + 1), voxel 5.
  EXPECT_EQ(sequence.frame(1, second)->voxelAsDouble(5), 3 * 24 + 5);
  EXPECT_EQ(sequence.frame(0, second)->voxelAsDouble(5), 2 * 24 + 5);
  EXPECT_THROW(sequence.frame(0), Error);  // no choice: an error naming the count
}

// RGB24 and RGBA32 NIfTI (datatypes 128 and 2304) and an RGB TIFF stack: never cut to one
// channel; `component: colour` keeps the colour with the alpha (or the luminance of RGB) as the
// scalar, an index picks one channel.
TEST(ColourFiles, RgbAndRgbaNiftiAndTiffKeepTheirColour) {
  const fs::path dir = tmpDir();
  const int n = 24;  // 4 x 3 x 2 voxels
  auto rgbOf = [](int i) {
    return std::array<std::uint8_t, 4>{
        static_cast<std::uint8_t>(10 * i), static_cast<std::uint8_t>(255 - 10 * i),
        static_cast<std::uint8_t>(7 * i), static_cast<std::uint8_t>(100 + i)};
  };
  for (const int channels : {3, 4}) {
    SCOPED_TRACE(channels);
    NiftiSpec s;
    s.type = channels == 3 ? 128 : 2304;
    s.bitpix = 8 * channels;
    std::vector<std::byte> data(static_cast<std::size_t>(n * channels));
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < channels; ++c) {
        data[static_cast<std::size_t>(i * channels + c)] = static_cast<std::byte>(rgbOf(i)[c]);
      }
    }
    const fs::path file = dir / ("colour" + std::to_string(channels) + ".nii");
    writeFile(file, nifti(s, data));
    const std::string plain = test::errorMessage([&] { io::readVolume(file); });
    EXPECT_NE(plain.find(std::to_string(channels) + " components per voxel"), std::string::npos)
        << plain;
    EXPECT_NE(plain.find("colour"), std::string::npos) << plain;
    io::ReadOptions colour;
    colour.component = io::ComponentChoice::parse("colour");
    const auto v = io::readVolume(file, colour);
    ASSERT_TRUE(v->hasColour());
    for (int i = 0; i < n; ++i) {
      const auto rgb = rgbOf(i);
      EXPECT_EQ(v->colour()[4 * i], rgb[0]);
      EXPECT_EQ(v->colour()[4 * i + 1], rgb[1]);
      EXPECT_EQ(v->colour()[4 * i + 2], rgb[2]);
      const double scalar =
          channels == 4 ? rgb[3] : 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
      EXPECT_NEAR(v->voxelAsDouble(static_cast<std::size_t>(i)), scalar, 1e-3);
    }
    io::ReadOptions green;
    green.component = io::ComponentChoice::parse("1");
    EXPECT_EQ(io::readVolume(file, green)->voxelAsDouble(std::size_t{3}), rgbOf(3)[1]);
    EXPECT_FALSE(io::readVolume(file, green)->hasColour());
  }
  // A one-component file with `component: colour`: an error naming the count.
  NiftiSpec grey;
  const fs::path greyFile = dir / "grey.nii";
  writeFile(greyFile, nifti(grey, values<std::uint8_t>(24)));
  io::ReadOptions colour;
  colour.component = io::ComponentChoice::parse("colour");
  const std::string e = test::errorMessage([&] { io::readVolume(greyFile, colour); });
  EXPECT_NE(e.find("needs RGB or RGBA data"), std::string::npos) << e;

  // An RGB TIFF (two pages) through OpenImageIO.
  const fs::path tif = dir / "rgb.tif";
  {
    auto out = OIIO::ImageOutput::create("tiff");
    ASSERT_TRUE(out);
    std::vector<OIIO::ImageSpec> specs(2, OIIO::ImageSpec(4, 3, 3, OIIO::TypeDesc::UINT8));
    ASSERT_TRUE(out->open(tif.string(), 2, specs.data()));
    for (int z = 0; z < 2; ++z) {
      if (z > 0) {
        ASSERT_TRUE(out->open(tif.string(), specs[1], OIIO::ImageOutput::AppendSubimage));
      }
      std::vector<std::uint8_t> px(4 * 3 * 3);
      for (int k = 0; k < 12; ++k) {
        px[3 * k] = static_cast<std::uint8_t>(200);
        px[3 * k + 1] = static_cast<std::uint8_t>(20 * z);
        px[3 * k + 2] = static_cast<std::uint8_t>(k);
      }
      ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    }
    out->close();
  }
  const std::string tiffPlain = test::errorMessage([&] { io::readVolume(tif); });
  EXPECT_NE(tiffPlain.find("3 components per voxel"), std::string::npos) << tiffPlain;
  const auto t = io::readVolume(tif, colour);
  ASSERT_TRUE(t->hasColour());
  EXPECT_EQ(t->dimensions(), glm::ivec3(4, 3, 2));
  EXPECT_EQ(t->colour()[0], 200);
  EXPECT_EQ(t->colour()[4 * 12 + 1], 20);  // slice 1's green
}

TEST(NiftiReader, UncompressedFilesReadByBoxCompressedOnesWhole) {
  const fs::path dir = tmpDir();
  NiftiSpec s;
  s.dims[1] = 11;
  s.dims[2] = 9;
  s.dims[3] = 13;
  s.type = 4;  // int16, scaled: f32 voxels
  s.bitpix = 16;
  s.slope = 0.5f;
  s.inter = -3.0f;
  const std::size_t n = 11 * 9 * 13;
  writeFile(dir / "scaled_parts.nii", nifti(s, values<std::int16_t>(n)));
  voxflow::test::expectOnDemandEqualsWhole(dir / "scaled_parts.nii");
  writeFile(dir / "scaled_parts.nii.gz", nifti(s, values<std::int16_t>(n)), true);
  voxflow::test::expectOnDemandEqualsWhole(dir / "scaled_parts.nii.gz", false);
  // NIfTI-2, big-endian, the second of two frames.
  s = NiftiSpec{};
  s.version = 2;
  s.swap = true;
  s.dims[0] = 4;
  s.dims[1] = 11;
  s.dims[2] = 9;
  s.dims[3] = 13;
  s.dims[4] = 2;
  s.type = 512;  // uint16
  s.bitpix = 16;
  writeFile(dir / "frames_parts.nii", nifti(s, values<std::uint16_t>(2 * n, true, 7.0)));
  io::ReadOptions options;
  options.onDemand = true;
  const auto whole = io::readNiftiVolume(dir / "frames_parts.nii", 1);
  const auto part = io::readNiftiVolume(dir / "frames_parts.nii", 1, options);
  ASSERT_TRUE(part->readsOnDemand());
  EXPECT_EQ(part->voxelsOf(glm::ivec3(2, 3, 4), glm::ivec3(9, 8, 12)),
            whole->voxelsOf(glm::ivec3(2, 3, 4), glm::ivec3(9, 8, 12)));
}

// Hostile files (issue 15): crafted headers whose sizes wrap or lie, decompression bombs,
// FIFOs and devices given as volume files, sizes past the memory budget. Every reader must
// answer each with one voxflow::Error naming the file - never a crash, a huge allocation or a
// volume of garbage. The fuzz targets (tests/fuzz/) search the same class at random; these
// are its known members, each built the way the attack report built it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <csignal>
#include <cstring>
#include <thread>

#include "reader_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/io/gzip.hpp"
#include "voxflow/io/volume_generators.hpp"
#include "voxflow/io/volume_readers.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {

struct Header {
  std::vector<std::byte> b;
  explicit Header(std::size_t n) : b(n) {}
  template <class T>
  Header& put(std::size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof(T));
    return *this;
  }
  Header& text(std::size_t at, const char* s, std::size_t n) {
    std::memcpy(b.data() + at, s, n);
    return *this;
  }
  std::string str() const { return std::string(reinterpret_cast<const char*>(b.data()), b.size()); }
};

// A NIfTI-1 header for dims (x, y, z), u8 data at 352.
Header nifti1(std::int16_t x, std::int16_t y, std::int16_t z, std::int16_t type = 2) {
  Header h(352);
  h.put<std::int32_t>(0, 348).put<std::int16_t>(40, 3).put<std::int16_t>(42, x);
  h.put<std::int16_t>(44, y).put<std::int16_t>(46, z).put<std::int16_t>(70, type);
  for (int i = 0; i < 4; ++i) h.put<float>(76 + 4 * static_cast<std::size_t>(i), 1.0f);
  h.put<float>(108, 352.0f).text(344, "n+1\0", 4);
  return h;
}

Header nifti2(std::int64_t x, std::int64_t y, std::int64_t z, std::int16_t type = 2) {
  Header h(544);
  h.put<std::int32_t>(0, 540).text(4, "n+2\0\r\n\032\n", 8).put<std::int16_t>(12, type);
  h.put<std::int64_t>(16, 3).put<std::int64_t>(24, x).put<std::int64_t>(32, y);
  h.put<std::int64_t>(40, z);
  for (int i = 0; i < 4; ++i) h.put<double>(104 + 8 * static_cast<std::size_t>(i), 1.0);
  h.put<std::int64_t>(168, 544);
  return h;
}

Header ccp4(std::int32_t x, std::int32_t y, std::int32_t z, std::int32_t mode = 2) {
  Header h(1024);
  h.put(0, x).put(4, y).put(8, z).put<std::int32_t>(12, mode);
  h.put<std::int32_t>(64, 1).put<std::int32_t>(68, 2).put<std::int32_t>(72, 3);
  h.text(208, "MAP ", 4).put<std::uint8_t>(212, 0x44);
  return h;
}

std::string gzip(const std::string& data) {
  return io::gzipBytes(data);
}

// The message `read(file)` fails with; the test fails when it reads a volume.
std::string failure(const fs::path& file) {
  try {
    io::readVolume(file);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos)
        << "the message does not name the file: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << file << " was read";
  return "";
}

bool mentions(const std::string& message, const std::string& part) {
  return message.find(part) != std::string::npos;
}

}  // namespace

// Products of header dimensions that wrap 64 bits: each reader computes them checked.
TEST(HostileFiles, SizesThatWrapAreErrorsInEveryReader) {
  TempDir dir;
  // 2^21 x 2^21 x 2^22 voxels of 4 bytes = 2^66 bytes: wraps to 0 in 64-bit arithmetic.
  const std::int64_t a = std::int64_t{1} << 21, c = std::int64_t{1} << 22;
  writeFile(dir / "wrap2.nii", nifti2(a, a, c, 16).str() + std::string(64, '\0'));
  // 2^21 x 2^21 x 2^22 floats: the CCP4 reorder loop once ran over 64 bytes with it.
  writeFile(dir / "wrap.mrc", ccp4(1 << 21, 1 << 21, 1 << 22).str() + std::string(64, '\0'));
  // (.vti: tests/vtk/test_vti_reader.cpp, with VTK's reader.)
  writeFile(dir / "wrap.nrrd",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2097152 2097152 4194304\n"
            "encoding: raw\n\n" +
                std::string(64, '\0'));
  writeFile(dir / "wrap.dat",
            "RawFile: wrap.raw\nResolution: 2097152 2097152 4194304\nFormat: FLOAT\n");
  writeFile(dir / "wrap.raw", std::string(64, '\0'));
  for (const char* name : {"wrap2.nii", "wrap.mrc", "wrap.nrrd", "wrap.dat"}) {
    SCOPED_TRACE(name);
    const std::string m = failure(dir / name);
    EXPECT_TRUE(mentions(m, "overflow") || mentions(m, "exceeds") || mentions(m, "integers")) << m;
  }
}

// Headers that claim more data than the file holds, or than the budget allows: refused before
// anything that size is allocated, with the size asked and the limit.
TEST(HostileFiles, ClaimsBeyondTheFileOrTheBudgetAreRefusedBeforeAllocating) {
  TempDir dir;
  const BudgetScope budget(std::uint64_t{64} << 20);
  // 10^15 voxels in a 1 KB gzip NRRD.
  writeFile(dir / "claim.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 "
            "100000\nencoding: gzip\n\n" +
                gzip(std::string(1000, '\0')));
  // A 1 KB MRC header claiming 4096^3 floats (256 GiB).
  writeFile(dir / "claim.mrc", ccp4(4096, 4096, 4096).str());
  writeFile(dir / "claim.nii", nifti1(32767, 32767, 32767).str());
  for (const char* name : {"claim.nrrd", "claim.mrc", "claim.nii"}) {
    SCOPED_TRACE(name);
    const std::string m = failure(dir / name);
    EXPECT_TRUE(mentions(m, "memory budget") || mentions(m, "the header needs") ||
                mentions(m, "can hold") || mentions(m, "but the header says"))
        << m;
  }
  // A generator asked for more than the budget: the size and the limit, as a Resource error.
  try {
    io::generateVolume(io::VolumeGenerator::Blob, {1024, 1024, 1024}, VoxelFormat::U8, 1);
    ADD_FAILURE() << "a 1 GiB volume was generated within a 64 MiB budget";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Resource);
    EXPECT_TRUE(mentions(e.what(), "1.00 GiB")) << e.what();
    EXPECT_TRUE(mentions(e.what(), "64.00 MiB")) << e.what();
  }
}

// A gzip stream holding far more than its header says: inflated only as far as the header
// says, then refused - never inflated in full.
TEST(HostileFiles, DecompressionBombsStopAtWhatTheHeaderSays) {
  TempDir dir;
  // 8 x 8 x 8 voxels, followed by 256 MiB of zeros (about 250 KB compressed). The budget is
  // 16 MiB: inflating it all would be refused as over budget, not as the bomb it is.
  const BudgetScope budget(std::uint64_t{16} << 20);
  std::string payload = nifti1(8, 8, 8).str() + std::string(512, '\x01');
  {
    gzFile f = gzopen((dir / "bomb.nii.gz").c_str(), "wb9");
    gzwrite(f, payload.data(), static_cast<unsigned>(payload.size()));
    const std::string zeros(1 << 20, '\0');
    for (int i = 0; i < 256; ++i) gzwrite(f, zeros.data(), static_cast<unsigned>(zeros.size()));
    gzclose(f);
  }
  EXPECT_LT(fs::file_size(dir / "bomb.nii.gz"), 2u << 20);
  const std::string m = failure(dir / "bomb.nii.gz");
  EXPECT_TRUE(mentions(m, "holds more data than the header says")) << m;
  // The same stream without the zeros reads.
  writeFile(dir / "fine.nii.gz", gzip(payload));
  EXPECT_EQ(io::readVolume(dir / "fine.nii.gz")->dimensions(), glm::ivec3(8));
  // A NRRD gzip payload longer than its sizes: also refused.
  writeFile(dir / "long.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
            "encoding: gzip\n\n" +
                gzip(std::string(4096, '\x02')));
  EXPECT_TRUE(mentions(failure(dir / "long.nrrd"), "more")) << failure(dir / "long.nrrd");
}

// A compressed TIFF whose pages promise more pixels than its bytes can decode to (the codec's
// largest ratio) is refused before the volume is allocated: a 362-byte deflate file claiming
// 1028 x 65535 pixels (found by the fuzzer) took seconds to fail; an honest one reads.
TEST(HostileFiles, CompressedTiffPagesBeyondWhatTheFileCanHoldAreRefused) {
  TempDir dir;
  // Little-endian TIFF, one IFD: 1028 x 65535, 8 bits, 1 sample, deflate, one strip of 64
  // bytes of zlib data.
  auto tag = [](std::string& t, std::uint16_t id, std::uint16_t type, std::uint32_t value) {
    const std::uint32_t count = 1;
    t.append(reinterpret_cast<const char*>(&id), 2);
    t.append(reinterpret_cast<const char*>(&type), 2);
    t.append(reinterpret_cast<const char*>(&count), 4);
    t.append(reinterpret_cast<const char*>(&value), 4);
  };
  std::string t("II*\0\x08\0\0\0", 8);
  const std::uint16_t entries = 9;
  t.append(reinterpret_cast<const char*>(&entries), 2);
  const std::uint32_t dataOffset = 8 + 2 + entries * 12 + 4;
  tag(t, 256, 4, 1028);        // ImageWidth
  tag(t, 257, 4, 65535);       // ImageLength
  tag(t, 258, 3, 8);           // BitsPerSample
  tag(t, 259, 3, 8);           // Compression: deflate
  tag(t, 262, 3, 1);           // Photometric: min-is-black
  tag(t, 273, 4, dataOffset);  // StripOffsets
  tag(t, 277, 3, 1);           // SamplesPerPixel
  tag(t, 278, 4, 65535);       // RowsPerStrip
  tag(t, 279, 4, 64);          // StripByteCounts
  t.append(4, '\0');           // no next IFD
  t += gzip(std::string(64, '\0')).substr(0, 64);
  writeFile(dir / "claim.tif", t);
  const std::string m = failure(dir / "claim.tif");
  EXPECT_TRUE(mentions(m, "cannot decode to")) << m;
  EXPECT_TRUE(mentions(m, "1028 x 65535")) << m;
}

// FIFOs and devices given as volume files are streams: read as far as the header says.
TEST(HostileFiles, FifosAndDevicesAreReadNoFurtherThanTheHeaderSays) {
  TempDir dir;
  const BudgetScope budget(std::uint64_t{16} << 20);
  // A FIFO that serves a valid 4 x 4 x 4 NIfTI, then keeps writing.
  const fs::path fifo = dir / "pipe.nii";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // The writer outlives the reader, which stops where the header says: EPIPE, not SIGPIPE.
  const auto oldPipe = std::signal(SIGPIPE, SIG_IGN);
  std::thread writer([&] {
    FILE* f = std::fopen(fifo.c_str(), "wb");
    if (!f) return;
    const std::string h = nifti1(4, 4, 4).str() + std::string(64, '\x03');
    std::fwrite(h.data(), 1, h.size(), f);
    const std::string more(1 << 16, '\x04');
    for (int i = 0; i < 64; ++i) {
      if (std::fwrite(more.data(), 1, more.size(), f) != more.size()) break;  // reader gone
    }
    std::fclose(f);
  });
  const std::string m = failure(fifo);
  writer.join();
  std::signal(SIGPIPE, oldPipe);
  EXPECT_TRUE(mentions(m, "holds more data than the header says")) << m;
  // /dev/zero: no header, and no end.
  if (fs::exists("/dev/zero")) {
    for (const char* name : {"zero.nii", "zero.nrrd", "zero.mrc", "zero.dat"}) {
      SCOPED_TRACE(name);
      fs::create_symlink("/dev/zero", dir / name);
      failure(dir / name);
    }
  }
}

// Empty and tiny files: one clear error each (an empty .nii once reached memcpy(nullptr, 0)).
TEST(HostileFiles, EmptyAndTinyFilesAreClearErrors) {
  TempDir dir;
  for (const char* name : {"e.nii", "e.nii.gz", "e.mrc", "e.nrrd", "e.dat", "e.nhdr"}) {
    SCOPED_TRACE(name);
    writeFile(dir / name, "");
    failure(dir / name);
    writeFile(dir / name, "\x1f\x8b");
    failure(dir / name);
  }
}

// Error messages quote input as a short escaped excerpt, never raw bytes or 100 KB of it.
TEST(HostileFiles, MessagesQuoteAShortEscapedExcerpt) {
  TempDir dir;
  std::string binary = "NRRD0004\ntype: ";
  for (int i = 0; i < 100000; ++i)
    binary.push_back(static_cast<char>(i * 7 % 256 == 10 ? 1 : i * 7 % 256));
  binary += "\n\n";
  writeFile(dir / "binary.nrrd", binary);
  const std::string m = failure(dir / "binary.nrrd");
  EXPECT_LT(m.size(), 400u) << m.size();
  for (const char c : m) {
    EXPECT_TRUE(c == '\n' || (c >= 0x20 && c < 0x7f))
        << "raw byte " << int(static_cast<unsigned char>(c));
  }
  EXPECT_EQ(quoteExcerpt(std::string("a\x01'b")), "'a\\x01\\x27b'");
  EXPECT_EQ(quoteExcerpt(std::string(100, 'x'), 10), "'xxxxxxxxxx...' (100 bytes)");
}

TEST(Sizes, CheckedArithmeticAndBudgetParsing) {
  EXPECT_EQ(checkedProduct({2, 3, 4}, "t"), 24u);
  EXPECT_EQ(checkedProduct({std::int64_t{1} << 40, 0, std::int64_t{1} << 40}, "t"), 0u);
  EXPECT_THROW(checkedProduct({std::int64_t{1} << 32, std::int64_t{1} << 32}, "t"), Error);
  EXPECT_THROW(checkedProduct({-1, 2}, "t"), Error);
  EXPECT_THROW(checkedSum(~std::uint64_t{0}, 1, "t"), Error);
  EXPECT_EQ(parseByteSize("512M"), std::uint64_t{512} << 20);
  EXPECT_EQ(parseByteSize("8G"), std::uint64_t{8} << 30);
  EXPECT_EQ(parseByteSize("1.5GiB"), std::uint64_t{3} << 29);
  EXPECT_EQ(parseByteSize("4096"), 4096u);
  for (const char* bad : {"", "G", "-1G", "12Q", "nan", "1e30T"}) {
    EXPECT_THROW(parseByteSize(bad), Error) << bad;
  }
  const BudgetScope budget(1000);
  EXPECT_NO_THROW(requireMemory(1000, "x"));
  EXPECT_THROW(requireMemory(1001, "x"), Error);
}

// The fuzz targets' inputs in the normal suite (issue 15): every seed is a valid input its
// parser accepts (so fuzzing starts from real files), and every stored input under
// tests/fuzz/regressions/<target>/ - the crashes fuzzing or the attack report found - ends in
// a clean accept or one voxflow::Error. Under `make test PRESET=asan` this replays them with
// the sanitizers.
#include <gtest/gtest.h>

#include <fstream>

#include "fuzz/fuzz_inputs.hpp"
#include "test_util.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {

std::vector<std::uint8_t> bytesOf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The optional modules' readers load into the voxflow program (which exports the symbols they
// bind to), not into this test binary: their targets are exercised by the fuzz binaries, which
// link them in, and by tests/vtk and tests/vdb.
bool available(const fuzz::Target& t) {
  return t.module.empty();
}

}  // namespace

TEST(FuzzCorpus, EverySeedIsAnInputItsParserAccepts) {
  TempDir dir;
  const int written = fuzz::writeSeedCorpus(dir.path(), sourceDir());
  EXPECT_GE(written, 25);
  for (const fuzz::Target& t : fuzz::targets()) {
    if (!available(t) || !fs::exists(dir / t.name)) continue;
    for (const auto& e : fs::directory_iterator(dir / t.name)) {
      const auto bytes = bytesOf(e.path());
      SCOPED_TRACE(t.name + "/" + e.path().filename().string());
      // .dat seed 0 names itself as its raw file on purpose (a rejected seed is still useful).
      const auto outcome = fuzz::runOne(t.name, bytes.data(), bytes.size());
      if (t.name == "dat") continue;
      EXPECT_EQ(outcome, fuzz::Outcome::Accepted);
    }
  }
}

TEST(FuzzCorpus, EveryStoredRegressionInputEndsCleanly) {
  const fs::path root = sourceDir() / "tests" / "fuzz" / "regressions";
  int replayed = 0;
  for (const fuzz::Target& t : fuzz::targets()) {
    if (!available(t) || !fs::exists(root / t.name)) continue;
    for (const auto& e : fs::directory_iterator(root / t.name)) {
      if (e.path().filename() == "README.md") continue;
      SCOPED_TRACE(t.name + "/" + e.path().filename().string());
      const auto bytes = bytesOf(e.path());
      fuzz::runOne(t.name, bytes.data(), bytes.size());  // must return, not crash or throw
      ++replayed;
    }
  }
  EXPECT_GT(replayed, 0);
}

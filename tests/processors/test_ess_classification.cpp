// ESS info carries the classification it was made for (issue 16): an ESS ray caster whose
// transfer function sees values the generator's hides fails with both processors named and
// the fix, instead of skipping bricks it should sample (the unlinked strands_octree.vfw once
// rendered 1.8% of its pixels wrong with exit 0). A generator function that is provably wider
// is fine and gives the linked image.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/ess/brick_info.hpp"
#include "voxflow/io/volume_generators.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {

std::string unlinked(const std::string& raycaster, const std::string& essTf) {
  std::string ws = readFile(sourceDir() / "workspaces" / "strands_octree.vfw");
  auto cut = [&](const std::string& line) {
    const auto at = ws.find(line);
    EXPECT_NE(at, std::string::npos) << line;
    ws.erase(at, line.size());
  };
  cut("  - raycaster.transferFunction <-> ess.transferFunction\n");
  ws.replace(ws.find("type: OctreeRaycaster"), std::string("type: OctreeRaycaster").size(),
             "type: " + raycaster);
  ws.replace(ws.find("      brickSize: 8\n"), std::string("      brickSize: 8\n").size(),
             "      brickSize: 8\n      transferFunction:\n" + essTf);
  return ws;
}

const std::string kNarrower =  // visible from 0.3 only: hides the caster's 0.2..0.3
    "        - {value: 0.0, color: [0, 0, 0, 0]}\n"
    "        - {value: 0.3, color: [0.2, 0.7, 0.3, 0]}\n"
    "        - {value: 0.45, color: [0.3, 0.85, 0.35, 0.5]}\n"
    "        - {value: 1.0, color: [1.0, 0.95, 0.6, 1.0]}\n";
const std::string kWider =  // visible from 0.1: covers the caster's
    "        - {value: 0.0, color: [0, 0, 0, 0]}\n"
    "        - {value: 0.1, color: [0.2, 0.7, 0.3, 0]}\n"
    "        - {value: 1.0, color: [1.0, 0.95, 0.6, 1.0]}\n";

}  // namespace

TEST(EssClassification, AnUncoveredTransferFunctionIsAnErrorNamingBothProcessors) {
  TempDir dir;
  for (const char* caster : {"OctreeRaycaster", "BvhRaycaster", "BrickLightFieldRaycaster"}) {
    SCOPED_TRACE(caster);
    const fs::path ws = dir / (std::string(caster) + ".vfw");
    writeFile(ws, unlinked(caster, kNarrower));
    const auto r = runCli({"run", ws.string(), "-o", (dir / "out.png").string(), "-q", "--set",
                           "eep.imageSize=[64,64]", "--set", "source.dimensions=[48,48,48]"});
    EXPECT_EQ(r.code, 1) << r.err;
    for (const char* part : {"'ess'", "'raycaster'", "classified for another transfer function",
                             "raycaster.transferFunction <-> ess.transferFunction"}) {
      EXPECT_NE(r.err.find(part), std::string::npos) << part << "\n" << r.err;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "out.png"));
    // validate finds it without rendering.
    const auto v = runCli({"validate", ws.string()});
    EXPECT_EQ(v.code, 1) << v.out;
    EXPECT_NE(v.err.find("classified for another transfer function"), std::string::npos) << v.err;
  }
  writeFile(dir / "wider.vfw", unlinked("OctreeRaycaster", kWider));
  EXPECT_EQ(runCli({"validate", (dir / "wider.vfw").string()}).code, 0);
}

TEST(EssClassification, AWiderGeneratorTransferFunctionGivesTheLinkedImage) {
  TempDir dir;
  writeFile(dir / "wider.vfw", unlinked("OctreeRaycaster", kWider));
  const std::vector<std::string> small = {"-q", "--set", "eep.imageSize=[64,64]", "--set",
                                          "source.dimensions=[48,48,48]"};
  auto run = [&](const fs::path& ws, const fs::path& out) {
    std::vector<std::string> args = {"run", ws.string(), "-o", out.string()};
    args.insert(args.end(), small.begin(), small.end());
    return runCli(args);
  };
  ASSERT_EQ(run(dir / "wider.vfw", dir / "wider.png").code, 0);
  ASSERT_EQ(run(sourceDir() / "workspaces" / "strands_octree.vfw", dir / "linked.png").code, 0);
  EXPECT_EQ(readFile(dir / "wider.png"), readFile(dir / "linked.png"));
}

TEST(EssClassification, CoverageIsBinWise) {
  const auto volume =
      io::generateVolume(io::VolumeGenerator::Noise, {16, 16, 16}, VoxelFormat::U8, 3);
  ess::BrickInfo info;
  info.stats = ess::computeBrickStatistics(*volume, 8, 64);
  TransferFunction narrow({{0.0, {0, 0, 0, 0}}, {0.5, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}});
  TransferFunction wide({{0.0, {0, 0, 0, 0}}, {0.2, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 1}}});
  info.visibleBins = ess::contributesMask(narrow, 64, 256);
  info.madeBy = "gen";
  EXPECT_NO_THROW(ess::requireClassificationCovered(info, narrow, 256, "caster"));
  const std::string m =
      errorMessage([&] { ess::requireClassificationCovered(info, wide, 256, "caster"); });
  EXPECT_NE(m.find("'caster' can see values in [0.188"), std::string::npos) << m;
  info.visibleBins = ess::contributesMask(wide, 64, 256);
  EXPECT_NO_THROW(ess::requireClassificationCovered(info, narrow, 256, "caster"));
  info.visibleBins.clear();
  EXPECT_THROW(ess::requireClassificationCovered(info, narrow, 256, "caster"), Error);
}

// voxflow compare and voxflow regress as a user meets them.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>
#include "test_util.hpp"

#include "voxflow/io/image_io.hpp"
#include "voxflow/reference/image_metrics.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
void writeFlat(const std::filesystem::path& p, float value, int changed = 0) {
  Image img({8, 8}, PixelFormat::RGBA32F);
  std::vector<float> px(8 * 8 * 4, value);
  for (int i = 0; i < changed; ++i) px[static_cast<std::size_t>(i) * 4] = value + 0.1f;
  for (std::size_t i = 3; i < px.size(); i += 4) px[i] = 1.0f;
  img.setColor(px);
  io::writeImage(img, p);
}
}  // namespace

TEST(CliCompare, PrintsMetricsWritesADiffAndFailsBeyondTheTolerance) {
  TempDir dir;
  writeFlat(dir / "a.exr", 0.5f);
  writeFlat(dir / "b.exr", 0.5f, 4);  // 4 of 64 pixels differ by 0.1
  auto r = runCli({"compare", (dir / "a.exr").string(), (dir / "b.exr").string()});
  EXPECT_EQ(r.code, 5) << r.out << r.err;
  EXPECT_NE(r.out.find("fail_fraction 0.0625 (4 of 64"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_abs 0.1"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "a.diff.png"));
  r = runCli({"compare", (dir / "a.exr").string(), (dir / "b.exr").string(), "--max-fail-fraction",
              "0.1", "--diff", (dir / "d.png").string()});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "d.png"));
  r = runCli(
      {"compare", (dir / "a.exr").string(), (dir / "b.exr").string(), "--threshold", "30/255"});
  EXPECT_EQ(r.code, 0) << r.out;  // 0.1 < 30/255
  EXPECT_EQ(runCli({"compare", (dir / "a.exr").string()}).code, 2);
  EXPECT_EQ(
      runCli({"compare", (dir / "a.exr").string(), (dir / "b.exr").string(), "--threshold", "-1"})
          .code,
      2);
  EXPECT_EQ(runCli({"compare", (dir / "a.exr").string(), (dir / "none.exr").string()}).code, 1);
}

TEST(CliRegress, PassesFailsAndUpdatesWithAReport) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("x.png", 24));
  writeFile(dir / "cases.yaml",
            "cases:\n  - name: small\n    workspace: w.vfw\n    threshold: 2/255\n"
            "    maxFailFraction: 0\n");
  const std::string out = (dir / "report").string();
  // No reference yet: a failure that says how to make one.
  auto r = runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q"});
  EXPECT_EQ(r.code, 5);
  EXPECT_NE(r.out.find("regress --update"), std::string::npos) << r.out;
  // --update writes it; then the same render passes.
  EXPECT_EQ(
      runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q", "--update"})
          .code,
      0);
  EXPECT_TRUE(std::filesystem::exists(dir / "small.png"));
  r = runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q"});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("pass"), std::string::npos);
  const std::string html = readFile(dir / "report" / "index.html");
  for (const char* s : {"small.png", "small.reference.png", "small.diff.png", "1 passed"}) {
    EXPECT_NE(html.find(s), std::string::npos) << s;
  }
  // A changed rendering fails.
  writeFile(dir / "cases.yaml",
            "cases:\n  - name: small\n    workspace: w.vfw\n    set: "
            "[\"raycaster.background=[1,0,0,1]\"]\n"
            "    threshold: 2/255\n    maxFailFraction: 0\n");
  r = runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q"});
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.out.find("FAIL"), std::string::npos);
  // A broken case is an error naming the config line; the run goes on and fails.
  writeFile(dir / "cases.yaml", "cases:\n  - name: broken\n    workspace: missing.vfw\n");
  r = runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q"});
  EXPECT_EQ(r.code, 5);
  EXPECT_NE(r.out.find("cases.yaml:2"), std::string::npos) << r.out;
  writeFile(dir / "cases.yaml", "cases:\n  - name: x\n    workspace: w.vfw\n    tolerance: 1\n");
  r = runCli({"regress", "--config", (dir / "cases.yaml").string(), "-o", out, "-q"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown key 'tolerance'"), std::string::npos) << r.err;
}

TEST(CliBench, WritesCsvJsonForEverySweepPointAndView) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("never-written.png", 16));
  const auto r =
      runCli({"bench", (dir / "w.vfw").string(), "--sweep", "raycaster.samplingRate=0.5,2",
              "--sweep", "eep.imageSize=[16,16],[12,8]", "--orbit", "2", "--frames", "2",
              "--reference-rate", "4", "-o", (dir / "b").string(), "-q"});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const std::string csv = readFile(dir / "b" / "bench.csv");
  std::size_t lines = 0;
  for (char c : csv) lines += c == '\n';
  EXPECT_EQ(lines, 1u + 4u);  // header + 2 x 2 configurations
  EXPECT_NE(csv.find("raycaster.samplingRate=0.5 eep.imageSize=[12,8]"), std::string::npos) << csv;
  const YAML::Node json = YAML::LoadFile((dir / "b" / "bench.json").string());  // JSON is YAML
  ASSERT_EQ(json["results"].size(), 4u);
  const YAML::Node first = json["results"][0];
  EXPECT_GT(first["wall_ms"]["median"].as<double>(), 0.0);
  EXPECT_GT(first["rmse"].as<double>(), 0.0);
  EXPECT_GT(first["gpu_bytes"].as<double>(), 0.0);
  EXPECT_GT(first["samples_per_second"].as<double>(), 0.0);
  EXPECT_EQ(json["config"]["views"].as<int>(), 2);
  // Four times the sampling rate: about four times the samples (early termination aside).
  const double coarse = json["results"][0]["samples_per_frame"].as<double>();
  const double fine = json["results"][2]["samples_per_frame"].as<double>();
  EXPECT_GT(fine, 2.5 * coarse);
  EXPECT_LT(fine, 4.5 * coarse);
  // Finer sampling is closer to the reference.
  EXPECT_LT(json["results"][2]["rmse"].as<double>(), json["results"][0]["rmse"].as<double>());
  EXPECT_FALSE(std::filesystem::exists(dir / "never-written.png"));  // exports are not run
  EXPECT_EQ(runCli({"bench", (dir / "w.vfw").string(), "--sweep", "nope.rate=1"}).code, 1);
  EXPECT_EQ(runCli({"bench", (dir / "w.vfw").string(), "--frames", "0"}).code, 2);
}

// A configuration that fails is reported and left out; the others run and are written, and the
// run ends with the failure's exit code.
TEST(CliBench, AFailingConfigurationIsReportedAndTheOthersRun) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("never-written.png", 12));
  const auto r = runCli({"bench", (dir / "w.vfw").string(), "--sweep",
                         "raycaster.samplingRate=0.5,-1,2", "--frames", "1", "--rounds", "2",
                         "--no-reference", "-o", (dir / "b").string(), "-q"});
  EXPECT_EQ(r.code, 1) << r.err << r.out;
  EXPECT_NE(r.err.find("configuration 'raycaster.samplingRate=-1' failed"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1 of 3 configurations failed"), std::string::npos) << r.err;
  const std::string csv = readFile(dir / "b" / "bench.csv");
  std::size_t lines = 0;
  for (char c : csv) lines += c == '\n';
  EXPECT_EQ(lines, 1u + 2u) << csv;  // header + the two that ran
  EXPECT_EQ(csv.find("samplingRate=-1"), std::string::npos) << csv;
  const YAML::Node json = YAML::LoadFile((dir / "b" / "bench.json").string());
  ASSERT_EQ(json["results"].size(), 2u);
  ASSERT_EQ(json["failed"].size(), 1u);
  EXPECT_EQ(json["failed"][0]["config"].as<std::string>(), "raycaster.samplingRate=-1");
  EXPECT_GT(json["results"][1]["wall_ms"]["median"].as<double>(), 0.0);
}

// --rounds runs the configurations in turn, round after round: every configuration's times come
// from all rounds, its errors are those of a single round.
TEST(CliBench, RoundsRunTheConfigurationsInTurn) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("never-written.png", 12));
  auto run = [&](const std::string& rounds, const std::filesystem::path& out) {
    return runCli({"bench", (dir / "w.vfw").string(), "--sweep", "raycaster.samplingRate=0.5,2",
                   "--frames", "2", "--rounds", rounds, "--reference-rate", "2",
                   "--reference-max-rate", "4", "-o", out.string()});
  };
  const auto three = run("3", dir / "three");
  ASSERT_EQ(three.code, 0) << three.err << three.out;
  const auto one = run("1", dir / "one");
  ASSERT_EQ(one.code, 0) << one.err << one.out;
  const YAML::Node a = YAML::LoadFile((dir / "three" / "bench.json").string());
  const YAML::Node b = YAML::LoadFile((dir / "one" / "bench.json").string());
  EXPECT_EQ(a["config"]["rounds"].as<int>(), 3);
  ASSERT_EQ(a["results"].size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a["results"][i]["timed_frames"].as<int>(), 6);
    EXPECT_EQ(b["results"][i]["timed_frames"].as<int>(), 2);
    EXPECT_EQ(a["results"][i]["rmse"].as<double>(), b["results"][i]["rmse"].as<double>());
  }
  // The progress line names each configuration and round: both configurations in round 1,
  // then both in round 2.
  const std::string& err = three.err;
  const auto at = [&](const std::string& s) { return err.find(s); };
  const std::size_t a1 = at("samplingRate=0.5 (round 1)"), b1 = at("samplingRate=2 (round 1)");
  const std::size_t a2 = at("samplingRate=0.5 (round 2)"), b3 = at("samplingRate=2 (round 3)");
  ASSERT_NE(a1, std::string::npos) << err;
  ASSERT_NE(b3, std::string::npos) << err;
  EXPECT_LT(a1, b1);
  EXPECT_LT(b1, a2);
  EXPECT_LT(a2, b3);
  EXPECT_EQ(runCli({"bench", (dir / "w.vfw").string(), "--rounds", "0"}).code, 2);
}

// --peak measures each caster's sampling loop alone, in GL by stage and in C++ where it covers
// the variant (shading: not), and reports the caster's share of its peak.
TEST(CliBench, PeakReportsTheSamplingLoopAndTheShareOfIt) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("never-written.png", 12));
  for (const char* shading : {"false", "true"}) {
    const auto out = dir / shading;
    const auto r =
        runCli({"bench", (dir / "w.vfw").string(), "--peak", "--no-reference", "--frames", "1",
                "--set", std::string("raycaster.shading=") + shading, "-o", out.string()});
    ASSERT_EQ(r.code, 0) << r.err << r.out;
    EXPECT_NE(r.out.find("% peak"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("sampling loop alone"), std::string::npos) << r.out;
    const YAML::Node j = YAML::LoadFile((out / "bench.json").string());
    EXPECT_TRUE(j["config"]["peak"].as<bool>());
    const YAML::Node row = j["results"][0];
    const double fetch = row["loop_fetch_samples_per_second"].as<double>();
    const double peak = row["loop_peak_samples_per_second"].as<double>();
    EXPECT_GT(fetch, 0.0);
    EXPECT_GT(row["loop_classify_samples_per_second"].as<double>(), 0.0);
    EXPECT_GT(peak, 0.0);
    EXPECT_NEAR(row["share_of_peak"].as<double>(), row["samples_per_second"].as<double>() / peak,
                1e-9 * peak);
    if (std::string(shading) == "false") {
      EXPECT_GT(row["cpu_loop_samples_per_second"].as<double>(), 0.0);
      EXPECT_FALSE(row["cpu_loop_instruction_set"].as<std::string>().empty());
    } else {
      EXPECT_TRUE(row["cpu_loop_samples_per_second"].IsNull());
    }
  }
}

// The reference of every configuration of a sweep is the one a run of that configuration alone
// computes: a reference cache keyed by anything less than the scene's content (a volume's
// address, say, which the next configuration's volume can reuse) fails this.
TEST(CliBench, EveryConfigurationOfASweepGetsItsOwnReference) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("never-written.png", 12));
  const std::vector<std::string> common{"--set",
                                        "source.dimensions=[16,16,16]",
                                        "--orbit",
                                        "2",
                                        "--frames",
                                        "1",
                                        "--reference-rate",
                                        "2",
                                        "--reference-max-rate",
                                        "4",
                                        "--write-reference",
                                        "-q"};
  auto bench = [&](const std::vector<std::string>& sweeps, const std::filesystem::path& out) {
    std::vector<std::string> args{"bench", (dir / "w.vfw").string(), "-o", out.string()};
    args.insert(args.end(), sweeps.begin(), sweeps.end());
    args.insert(args.end(), common.begin(), common.end());
    const auto r = runCli(args);
    EXPECT_EQ(r.code, 0) << r.err << r.out;
    return YAML::LoadFile((out / "bench.json").string());
  };
  const YAML::Node all =
      bench({"--sweep", "source.generator=blob,noise,strands", "--sweep", "source.seed=1,2",
             "--sweep", "raycaster.volumeFilter=linear,nearest"},
            dir / "all");
  ASSERT_EQ(all["results"].size(), 12u);
  int compared = 0;
  for (std::size_t i = 0; i < all["results"].size(); ++i) {
    const YAML::Node row = all["results"][i];
    std::vector<std::string> sweeps;
    for (const auto& a : row["assignments"])
      sweeps.insert(sweeps.end(), {"--sweep", a.as<std::string>()});
    const YAML::Node alone = bench(sweeps, dir / ("alone" + std::to_string(i)));
    const YAML::Node files = row["reference_images"];
    const YAML::Node own = alone["results"][0]["reference_images"];
    ASSERT_EQ(files.size(), 2u);  // one per view of the orbit
    ASSERT_EQ(own.size(), 2u);
    for (std::size_t v = 0; v < 2; ++v) {
      const auto a = io::readImage(files[v].as<std::string>());
      const auto b = io::readImage(own[v].as<std::string>());
      EXPECT_EQ(reference::compareImages(*a, *b).maxAbs, 0.0)
          << row["config"].as<std::string>() << " view " << v;
      ++compared;
    }
    EXPECT_DOUBLE_EQ(row["rmse"].as<double>(), alone["results"][0]["rmse"].as<double>())
        << row["config"].as<std::string>();
  }
  EXPECT_EQ(compared, 24);
}

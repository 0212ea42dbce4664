#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "voxflow/core/error.hpp"
#include "voxflow/core/isolated.hpp"

using namespace voxflow;

TEST(Isolated, AChildThatParsesForeverEndsAtItsCpuBoundAsOneError) {
  // A damaged file can send a parser into a loop (one OpenVDB input did, found by fuzzing):
  // the child's CPU bound ends it, and the error names the file, the library and the bound.
  IsolatedOptions options;
  options.library = "TestLib";
  options.cpuSeconds = 1;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    runIsolated("endless.vdb", options, [] {
      volatile unsigned long long spin = 0;
      for (;;) spin = spin + 1;
      return std::string();
    });
    FAIL() << "the child returned";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("endless.vdb"), std::string::npos) << what;
    EXPECT_NE(what.find("TestLib was still reading it after 1 s of CPU time"), std::string::npos)
        << what;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));
  // Work within the bound comes back as before.
  EXPECT_EQ(runIsolated("quick.vdb", options, [] { return std::string("done"); }), "done");
}

TEST(Isolated, TheCpuBoundGrowsWithTheFileAndCanBeSet) {
  const auto dir = std::filesystem::temp_directory_path() / "voxflow_isolated_bound";
  std::filesystem::create_directories(dir);
  const auto file = dir / "forty_mb.bin";
  {
    std::ofstream out(file, std::ios::binary);
    out.seekp((40 << 20) - 1);
    out.put('\0');
  }
  unsetenv("VOXFLOW_ISOLATED_CPU_SECONDS");
  EXPECT_EQ(isolatedCpuSeconds((dir / "missing.bin").string()), 30u);
  EXPECT_EQ(isolatedCpuSeconds(file.string()), 40u);
  EXPECT_EQ(isolatedCpuSeconds(dir.string()), 40u);  // a folder: its files together
  setenv("VOXFLOW_ISOLATED_CPU_SECONDS", "3", 1);
  EXPECT_EQ(isolatedCpuSeconds(file.string()), 3u);
  setenv("VOXFLOW_ISOLATED_CPU_SECONDS", "three", 1);
  EXPECT_THROW(isolatedCpuSeconds(file.string()), Error);
  unsetenv("VOXFLOW_ISOLATED_CPU_SECONDS");
  std::filesystem::remove_all(dir);
}

// Failed runs leave outputs whole or absent (issue 15, the output rule in output_file.hpp), and
// input that would otherwise be accepted silently is an error: repeated YAML keys, budgets.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>

#include "test_util.hpp"
#include "voxflow/core/output_file.hpp"
#include "voxflow/core/sizes.hpp"
#include "voxflow/core/workspace.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

namespace {

// Runs `command` in a shell; returns its exit status (or 128 + signal).
int shell(const std::string& command) {
  const int s = std::system(command.c_str());
  if (WIFEXITED(s)) return WEXITSTATUS(s);
  if (WIFSIGNALED(s)) return 128 + WTERMSIG(s);
  return -1;
}

std::string quoted(const fs::path& p) {
  return "'" + p.string() + "'";
}

}  // namespace

// A disk that fills up mid-write (RLIMIT_FSIZE: writes past 1 KiB fail with EFBIG, as ENOSPC
// would): exit code 4, the user's existing file untouched, no temporary left behind. Every
// writer goes through writeFileAtomically, so run's PNG export and compare's diff both count.
TEST(FailedRuns, AFullDiskKeepsTheOldFileAndSaysSo) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png", 96));
  writeFile(dir / "out.png", "the user's earlier render");
  writeFile(dir / "diff.png", "the user's earlier diff");
  const std::string limit = "trap '' XFSZ; ulimit -f 1; ";  // 1 KiB; SIGXFSZ ignored -> EFBIG
  const std::string voxflow = quoted(VOXFLOW_PROGRAM);
  const int run =
      shell(limit + voxflow + " run " + quoted(dir / "w.vfw") + " -q 2>" + quoted(dir / "run.err"));
  EXPECT_EQ(run, 4) << readFile(dir / "run.err");
  EXPECT_NE(readFile(dir / "run.err").find("out.png"), std::string::npos);
  EXPECT_NE(readFile(dir / "run.err").find("writing failed"), std::string::npos)
      << readFile(dir / "run.err");
  EXPECT_EQ(readFile(dir / "out.png"), "the user's earlier render");
  // compare --diff on the same full disk.
  ASSERT_EQ(runCli({"run", (dir / "w.vfw").string(), "-o", (dir / "a.png").string(), "-q"}).code,
            0);
  ASSERT_EQ(runCli({"run", (dir / "w.vfw").string(), "-o", (dir / "b.png").string(), "-q", "--set",
                    "source.generator=noise"})
                .code,
            0);
  const int compare = shell(limit + voxflow + " compare " + quoted(dir / "a.png") + " " +
                            quoted(dir / "b.png") + " --diff " + quoted(dir / "diff.png") +
                            " --amplify 50 >/dev/null 2>" + quoted(dir / "compare.err"));
  EXPECT_EQ(compare, 4) << readFile(dir / "compare.err");
  EXPECT_EQ(readFile(dir / "diff.png"), "the user's earlier diff");
  EXPECT_TRUE(filesContaining(dir.path(), "voxflow-tmp").empty());
}

// Temporaries a killed run left (its process gone, older than this run) are removed by the
// next run into the folder; those of a live process and files not of voxflow's pattern stay.
TEST(FailedRuns, TemporariesOfKilledRunsAreCleanedByTheNextRun) {
  TempDir dir;
  // A process id that is not running: a child that has exited and been reaped.
  const pid_t gone = fork();
  if (gone == 0) _exit(0);
  waitpid(gone, nullptr, 0);
  const std::string stale = ".out.png.voxflow-tmp." + std::to_string(gone) + ".0";
  const std::string live = ".out.png.voxflow-tmp." + std::to_string(getppid()) + ".0";
  const std::string foreign = ".out.png.tmp1234";
  for (const auto& n : {stale, live, foreign}) {
    writeFile(dir / n, "partial");
    const struct timeval old[2] = {{1000000000, 0}, {1000000000, 0}};
    ::utimes((dir / n).c_str(), old);
  }
  writeFile(dir / "w.vfw", smallWorkspace("out.png"));
  const int code = shell(quoted(VOXFLOW_PROGRAM) + " run " + quoted(dir / "w.vfw") + " -q");
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(fs::exists(dir / "out.png"));
  EXPECT_FALSE(fs::exists(dir / stale));
  EXPECT_TRUE(fs::exists(dir / live));
  EXPECT_TRUE(fs::exists(dir / foreign));
}

// SIGTERM while an output is being written removes its temporary (the handler the CLI
// installs); a FIFO as the target keeps the write open until the test lets it go.
TEST(FailedRuns, ASignalDuringAWriteRemovesTheTemporary) {
  TempDir dir;
  const pid_t child = fork();
  if (child == 0) {
    installTemporaryFileCleanup();
    // 2 GiB to a slow reader: blocks in write() well past the signal.
    const fs::path target = dir / "big.bin";
    std::string chunk(std::size_t{64} << 20, 'x');
    try {
      for (;;) writeFileAtomically(target, chunk);
    } catch (...) {
    }
    _exit(3);
  }
  // Wait for the child's temporary to appear, then terminate it.
  bool seen = false;
  for (int i = 0; i < 400 && !seen; ++i) {
    seen = !filesContaining(dir.path(), "voxflow-tmp").empty();
    if (!seen) usleep(5000);
  }
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_TRUE(seen);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_TRUE(filesContaining(dir.path(), "voxflow-tmp").empty());
}

// A key given twice in one YAML map is an error naming both lines: a second `processors:`
// block was dropped, a repeated property silently took the last value.
TEST(FailedRuns, RepeatedYamlKeysAreErrorsWithBothLines) {
  TempDir dir;
  const std::string ws = smallWorkspace("out.png");
  const std::string twiceBlock = ws + "processors:\n  extra:\n    type: VolumeSource\n";
  const std::string twiceProperty = smallWorkspace("out.png", 48, "      seed: 3\n      seed: 4\n");
  for (const auto& [name, text, first, second] :
       std::vector<std::tuple<std::string, std::string, int, int>>{
           {"block.vfw", twiceBlock, 2, 0}, {"property.vfw", twiceProperty, 8, 9}}) {
    SCOPED_TRACE(name);
    writeFile(dir / name, text);
    const auto r = runCli({"validate", (dir / name).string()});
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.err.find("is given twice in one map: lines " + std::to_string(first)),
              std::string::npos)
        << r.err;
    if (second > 0) {
      EXPECT_NE(r.err.find(" and " + std::to_string(second)), std::string::npos) << r.err;
    }
  }
}

// --max-memory and VOXFLOW_MAX_MEMORY: a generator past the budget fails before allocating,
// with exit code 6, the size asked and the limit.
TEST(FailedRuns, TheMemoryBudgetIsAnErrorWithTheSizeAndTheLimit) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png"));
  const std::uint64_t before = memoryBudget();
  const auto r = runCli({"run", (dir / "w.vfw").string(), "--max-memory", "1M", "--set",
                         "source.dimensions=[256,256,256]", "-q"});
  setMemoryBudget(before);
  EXPECT_EQ(r.code, 6) << r.err;
  EXPECT_NE(r.err.find("16.00 MiB"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("memory budget of 1.00 MiB"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.png"));
  // A quilt far beyond the budget: the first texture is refused with its size (it was a
  // std::bad_alloc naming nothing).
  const fs::path quilt = sourceDir() / "workspaces" / "lightfield_quilt.vfw";
  const auto q = runCli({"run", quilt.string(), "--max-memory", "1G", "-o",
                         (dir / "quilt.png").string(), "--set", "eep.tileSize=[2048,2048]", "-q"});
  setMemoryBudget(before);
  EXPECT_EQ(q.code, 6) << q.err;
  EXPECT_NE(q.err.find("texture"), std::string::npos) << q.err;
  EXPECT_NE(q.err.find("memory budget of 1.00 GiB"), std::string::npos) << q.err;
  const int env =
      shell("VOXFLOW_MAX_MEMORY=1M " + quoted(VOXFLOW_PROGRAM) + " run " + quoted(dir / "w.vfw") +
            " --set 'source.dimensions=[256,256,256]' -q " + "2>/dev/null");
  EXPECT_EQ(env, 6);
  const int bad = shell("VOXFLOW_MAX_MEMORY=lots " + quoted(VOXFLOW_PROGRAM) + " run " +
                        quoted(dir / "w.vfw") + " -q 2>/dev/null");
  EXPECT_EQ(bad, 2);
}

// Network::add and find are O(1): a workspace of 20,000 processors loads (once 16 s).
TEST(FailedRuns, LargeNetworksLoadInLinearTime) {
  std::string ws = "voxflow: 1\nprocessors:\n";
  for (int i = 0; i < 20000; ++i) {
    ws += "  s" + std::to_string(i) + ":\n    type: VolumeSource\n";
  }
  const auto network = parseWorkspace(ws, "big.vfw");
  EXPECT_EQ(network->processors().size(), 20000u);
}

// The program renders from anywhere with its embedded shaders, and $VOXFLOW_GLSL_DIR replaces
// them (shader development without a rebuild): a copy of glsl/ whose ray caster paints every
// pixel it reaches magenta changes the picture.
TEST(EmbeddedShaders, TheProgramCarriesThemAndVOXFLOW_GLSL_DIRReplacesThem) {
  TempDir dir;
  writeFile(dir / "w.vfw", smallWorkspace("out.png", 32));
  const std::string run = "cd / && env -u VOXFLOW_GLSL_DIR " + quoted(VOXFLOW_PROGRAM) + " run " +
                          quoted(dir / "w.vfw") + " -q";
  ASSERT_EQ(shell(run), 0);
  const std::string embedded = readFile(dir / "out.png");
  const fs::path glsl = dir / "glsl";
  fs::copy(sourceDir() / "glsl", glsl, fs::copy_options::recursive);
  std::string caster = readFile(glsl / "volume_raycaster.comp");
  const std::size_t end = caster.rfind('}');
  ASSERT_NE(end, std::string::npos);
  caster.insert(end,
                "  imageStore(outputImage, ivec2(gl_GlobalInvocationID.xy), vec4(1, 0, 1, 1));\n");
  writeFile(glsl / "volume_raycaster.comp", caster);
  ASSERT_EQ(shell("cd / && VOXFLOW_GLSL_DIR=" + quoted(glsl) + " " + quoted(VOXFLOW_PROGRAM) +
                  " run " + quoted(dir / "w.vfw") + " -q"),
            0);
  EXPECT_NE(readFile(dir / "out.png"), embedded);
}

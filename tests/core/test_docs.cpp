// The documentation stands alone and stays true (issue 16): docs/architecture.md names every
// module folder and every registered processor, and no source cites a document outside the
// repository.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <set>

#include "register_processors.hpp"
#include "test_util.hpp"
#include "voxflow/core/registry.hpp"

using namespace voxflow;
using namespace voxflow::test;
namespace fs = std::filesystem;

TEST(Docs, ArchitectureListsEveryModuleAndProcessor) {
  const std::string page = readFile(sourceDir() / "docs" / "architecture.md");
  for (const auto& e : fs::directory_iterator(sourceDir() / "modules")) {
    if (!e.is_directory()) continue;
    const std::string name = "modules/" + e.path().filename().string();
    EXPECT_NE(page.find(name), std::string::npos) << name << " is not in docs/architecture.md";
  }
  registerBuiltinProcessors();
  for (const auto& info : ProcessorRegistry::instance().list()) {
    // Processors other tests register for themselves are not voxflow's.
    if (info.category == "test" || info.classIdentifier.rfind("Test", 0) == 0) continue;
    EXPECT_NE(page.find(info.classIdentifier), std::string::npos)
        << info.classIdentifier << " is not in docs/architecture.md";
  }
}

TEST(Docs, SourcesCiteOnlyDocumentsInTheRepository) {
  for (const char* top :
       {"modules", "integrations", "processors", "apps", "glsl", "tests", "bench", "docs"}) {
    for (const auto& e : fs::recursive_directory_iterator(sourceDir() / top)) {
      if (!e.is_regular_file()) continue;
      const std::string ext = e.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp" && ext != ".glsl" && ext != ".comp" && ext != ".md" &&
          ext != ".py" && ext != ".sh") {
        continue;
      }
      if (e.path().filename() == "test_docs.cpp") continue;
      const std::string text = readFile(e.path());
      for (const char* outside : {"../shared/", "DESIGN \xc2\xa7", "DESIGN.md"}) {
        EXPECT_EQ(text.find(outside), std::string::npos)
            << e.path() << " cites " << outside << " (write it into docs/ and cite that)";
      }
    }
  }
}

// Layering (docs/architecture.md): processors depend on modules, never the reverse. No file under
// modules/ includes a processor header (any header under processors/, by the path processors
// include it by) and no module's CMakeLists links the processors; what builds networks of
// processors for a host (the VTK mapper) lives in integrations/.
TEST(Docs, ModulesIncludeNoProcessor) {
  std::set<std::string> processorHeaders;
  const fs::path processors = sourceDir() / "processors";
  for (const auto& e : fs::recursive_directory_iterator(processors)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".hpp" || ext == ".h")) {
      processorHeaders.insert(fs::relative(e.path(), processors).generic_string());
    }
  }
  ASSERT_TRUE(processorHeaders.count("register_processors.hpp"));
  ASSERT_TRUE(processorHeaders.count("raycasting/volume_raycaster.hpp"));
  const std::regex include(R"re(#\s*include\s*"([^"]+)")re");
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(sourceDir() / "modules")) {
    if (!e.is_regular_file()) continue;
    const std::string text = readFile(e.path());
    if (e.path().filename() == "CMakeLists.txt") {
      EXPECT_EQ(text.find("voxflow::processors"), std::string::npos) << e.path();
      EXPECT_EQ(text.find("voxflow_processors"), std::string::npos) << e.path();
      continue;
    }
    const std::string ext = e.path().extension().string();
    if (ext != ".cpp" && ext != ".hpp" && ext != ".h") continue;
    ++files;
    for (std::sregex_iterator m(text.begin(), text.end(), include), end; m != end; ++m) {
      EXPECT_EQ(processorHeaders.count((*m)[1].str()), 0u)
          << e.path() << " includes the processor header " << (*m)[1].str();
    }
  }
  EXPECT_GT(files, 50);
}

// Options the code branches on are EnumProperty values compared as enums (issue 16): a misspelt
// option name in a comparison was silently false. No source compares a property's string with
// a literal.
TEST(Docs, OptionsAreComparedAsEnumsNotStrings) {
  const std::regex literalComparison(R"re(get\(\)\s*[!=]=\s*")re");
  for (const char* top : {"modules", "integrations", "processors", "apps"}) {
    for (const auto& e : fs::recursive_directory_iterator(sourceDir() / top)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp" && ext != ".h")) continue;
      const std::string text = readFile(e.path());
      EXPECT_FALSE(std::regex_search(text, literalComparison))
          << e.path() << " compares an option's string with a literal (use an EnumProperty)";
    }
  }
}

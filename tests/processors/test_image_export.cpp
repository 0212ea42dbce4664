#include "output/image_export.hpp"
#include "processors/processor_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/io/image_io.hpp"

using namespace voxflow;
using namespace voxflow::test;

namespace {
class GreyImage : public Processor {
 public:
  GreyImage() { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"GreyImage", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override {
    auto img = std::make_shared<Image>(glm::ivec2(4, 2), PixelFormat::RGBA32F);
    std::vector<float> px(32, 0.5f);
    img->setColor(px);
    out.setData(img);
  }
  DataOutport<Image> out{"image", ""};
};

struct Rig {
  Network net;
  ImageExport* exporter;
  Rig() {
    net.add("img", std::make_unique<GreyImage>());
    exporter = static_cast<ImageExport*>(&net.add("export", std::make_unique<ImageExport>()));
    net.connect("img.image", "export.image");
  }
};
}  // namespace

TEST(ImageExport, WritesTheFileAtomically) {
  TempDir dir;
  Rig rig;
  rig.exporter->file.set((dir / "x.png").string());
  EvaluationContext ctx;
  Evaluator(rig.net).evaluate(ctx);
  auto back = io::readImage(dir / "x.png");
  EXPECT_EQ(back->size(), glm::ivec2(4, 2));
  EXPECT_NEAR(back->pixel(1, 1).r, 0.5f, 1.0f / 255.0f);
  EXPECT_TRUE(filesContaining(dir.path(), ".tmp").empty());
}

TEST(ImageExport, UnwritablePathIsAnOutputErrorAndLeavesNothing) {
  TempDir dir;
  Rig rig;
  rig.exporter->file.set((dir / "missing" / "x.png").string());
  EvaluationContext ctx;
  try {
    Evaluator(rig.net).evaluate(ctx);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Output);
    EXPECT_EQ(e.context().processor, "export");
    EXPECT_EQ(e.context().property, "file");
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(ImageExport, RespectsOverwrite) {
  TempDir dir;
  writeFile(dir / "x.png", "keep");
  Rig rig;
  rig.exporter->file.set((dir / "x.png").string());
  rig.exporter->overwrite.set(false);
  EvaluationContext ctx;
  EXPECT_THROW(Evaluator(rig.net).evaluate(ctx), Error);
  EXPECT_EQ(readFile(dir / "x.png"), "keep");
  EXPECT_THROW(rig.exporter->file.set((dir / "x.jpg2").string()), Error);  // unsupported extension
}

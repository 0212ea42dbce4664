#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include "ess/ess_info_generator.hpp"
#include "gl/gl_test_util.hpp"
#include "test_util.hpp"
#include "voxflow/core/evaluator.hpp"
#include "voxflow/core/image.hpp"
#include "voxflow/core/volume.hpp"
#include "voxflow/core/workspace.hpp"
#include "voxflow/gl/context.hpp"
#include "voxflow/gl/objects.hpp"
#include "voxflow/gl/shader.hpp"

namespace voxflow::test {

// A source that publishes a given volume (for hand-made test volumes).
class FixedVolume : public Processor {
 public:
  explicit FixedVolume(std::shared_ptr<Volume> v) : v_(std::move(v)) { addPort(out); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"FixedVolume", "", "test", "", false, false};
    return i;
  }
  void process(EvaluationContext&) override { out.setData(v_); }
  DataOutport<Volume> out{"volume", ""};

 private:
  std::shared_ptr<Volume> v_;
};

// An evaluation context on one GL backend (created on first use, like the CLI does).
inline std::unique_ptr<EvaluationContext> glEvaluationContext(gl::Backend backend) {
  auto ctx = std::make_unique<EvaluationContext>();
  ctx->provide<gl::Context>([backend] { return gl::Context::create(backend); });
  ctx->provide<gl::ShaderCache>([] { return std::make_shared<gl::ShaderCache>(); });
  return ctx;
}

// A test suite run once per headless backend, with an evaluation context on it.
class BackendTest : public BothBackends {
 protected:
  void SetUp() override { ctx_ = glEvaluationContext(GetParam()); }
  std::unique_ptr<EvaluationContext> ctx_;
};

// Adds an ESSInfoGenerator "ess" with bricks of `brickSize`, fed by "source" and feeding
// `caster`'s brickInfo, its transfer function (and LUT size) following the ray caster's.
inline ESSInfoGenerator& addEssInfoFor(Network& net, const std::string& caster, int brickSize) {
  auto& ess = static_cast<ESSInfoGenerator&>(net.add("ess", std::make_unique<ESSInfoGenerator>()));
  ess.brickSize.set(brickSize);
  net.connect("source.volume", "ess.volume");
  net.connect("ess.brickInfo", caster + ".brickInfo");
  net.link(caster + ".transferFunction", "ess.transferFunction");
  net.link(caster + ".transferFunctionResolution", "ess.transferFunctionResolution");
  return ess;
}

// A sink that keeps the image it is given.
class KeepImage : public Processor {
 public:
  KeepImage() { addPort(in); }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepImage", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override { image = in.require(); }
  DataInport<Image> in{"image", ""};
  std::shared_ptr<const Image> image;
};

// A sink that keeps a pair of entry/exit images.
class KeepEntryExit : public Processor {
 public:
  KeepEntryExit() {
    addPort(entry);
    addPort(exit);
  }
  const ProcessorInfo& info() const override {
    static ProcessorInfo i{"KeepEntryExit", "", "test", "", true, false};
    return i;
  }
  void process(EvaluationContext&) override {
    entryImage = entry.require();
    exitImage = exit.require();
  }
  DataInport<Image> entry{"entry", ""};
  DataInport<Image> exit{"exit", ""};
  std::shared_ptr<const Image> entryImage, exitImage;
};

// An f32 volume of one value, longest side 1 world unit, value range [0, 1].
inline std::shared_ptr<Volume> constantVolume(glm::ivec3 dims, float value) {
  std::vector<float> f(static_cast<std::size_t>(dims.x) * dims.y * dims.z, value);
  std::vector<std::byte> bytes(f.size() * 4);
  std::memcpy(bytes.data(), f.data(), bytes.size());
  auto v = std::make_shared<Volume>(dims, VoxelFormat::F32, std::move(bytes));
  v->setSpacing(glm::dvec3(1.0 / std::max({dims.x, dims.y, dims.z})));
  v->setValueRange({0.0, 1.0});
  return v;
}

// Connects processors named source, eep, raycaster and keep into the usual chain, with the
// camera linked between entry/exit points and ray caster.
inline void connectRayCastingChain(Network& net) {
  net.connect("source.volume", "eep.volume");
  net.connect("source.volume", "raycaster.volume");
  net.connect("eep.entry", "raycaster.entry");
  net.connect("eep.exit", "raycaster.exit");
  net.connect("raycaster.image", "keep.image");
  net.link("eep.camera", "raycaster.camera");
}

struct ImageStats {
  double maxAbs = 0.0;
  bool anyNaN = false;
};

inline ImageStats compare(const std::vector<float>& a, const std::vector<double>& b) {
  ImageStats s;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i])) s.anyNaN = true;
    s.maxAbs = std::max(s.maxAbs, std::abs(static_cast<double>(a[i]) - b[i]));
  }
  return s;
}

inline ImageStats compare(const std::vector<float>& a, const std::vector<float>& b) {
  return compare(a, std::vector<double>(b.begin(), b.end()));
}

}  // namespace voxflow::test

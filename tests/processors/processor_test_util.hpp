#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "test_util.hpp"
#include "voxflow/core/evaluator.hpp"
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

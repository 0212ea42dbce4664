#include <gtest/gtest.h>

#include "gl/gl_test_util.hpp"
#include "voxflow/core/error.hpp"
#include "voxflow/gl/objects.hpp"

using namespace voxflow;
using namespace voxflow::test;

class GLObjects : public BothBackends {
 protected:
  void SetUp() override { ctx_ = gl::Context::create(GetParam()); }
  std::shared_ptr<gl::Context> ctx_;
};

TEST_P(GLObjects, TexturesRoundTrip) {
  std::vector<float> v3(4 * 3 * 2);
  for (std::size_t i = 0; i < v3.size(); ++i) v3[i] = static_cast<float>(i) * 0.5f;
  gl::Texture t3(GL_TEXTURE_3D, GL_R32F, {4, 3, 2}, GL_NEAREST);
  t3.upload(GL_RED, GL_FLOAT, v3.data());
  std::vector<float> back;
  t3.download(GL_RED, GL_FLOAT, back);
  EXPECT_EQ(back, v3);
  EXPECT_EQ(t3.byteSize(), v3.size() * 4);

  std::vector<float> layers(2 * 2 * 3 * 4, 0.25f);
  gl::Texture arr(GL_TEXTURE_2D_ARRAY, GL_RGBA32F, {2, 2, 3}, GL_NEAREST);
  arr.upload(GL_RGBA, GL_FLOAT, layers.data());
  arr.download(GL_RGBA, GL_FLOAT, back);
  EXPECT_EQ(back, layers);
}

TEST_P(GLObjects, FramebufferAndBuffers) {
  gl::Texture color(GL_TEXTURE_2D, GL_RGBA32F, {8, 8, 1});
  gl::Framebuffer fb;
  fb.attachColor(0, color);
  EXPECT_NO_THROW(fb.checkComplete());
  fb.bind();
  glViewport(0, 0, 8, 8);
  glClearColor(0.25f, 0.5f, 0.75f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  std::vector<float> px;
  color.download(GL_RGBA, GL_FLOAT, px);
  EXPECT_FLOAT_EQ(px[0], 0.25f);
  EXPECT_FLOAT_EQ(px[6], 0.75f);

  const std::vector<int> data{1, 2, 3, 4, 5};
  gl::Buffer ssbo(data.size() * sizeof(int), data.data());
  ssbo.bindBase(GL_SHADER_STORAGE_BUFFER, 0);
  std::vector<int> out(5);
  ssbo.download(0, out.size() * sizeof(int), out.data());
  EXPECT_EQ(out, data);
  const int seven = 7;
  ssbo.upload(4, sizeof(int), &seven);
  ssbo.download(0, out.size() * sizeof(int), out.data());
  EXPECT_EQ(out[1], 7);
}

TEST_P(GLObjects, TimerQueriesMeasure) {
  // As the CLI does: OSMesa's timestamps are not meaningful, so it measures wall time only.
  const bool timestamps = GetParam() != gl::Backend::OSMesa;
  gl::TimerQuery q(timestamps);
  EXPECT_LT(q.resultMs(), 0.0);  // not run yet
  q.begin();
  glClear(GL_COLOR_BUFFER_BIT);
  q.end();
  if (timestamps) {
    EXPECT_GE(q.resultMs(), 0.0);
  } else {
    EXPECT_LT(q.resultMs(), 0.0);  // "not measured", never a made-up number
  }
}

VOXFLOW_INSTANTIATE_BACKENDS(GLObjects);

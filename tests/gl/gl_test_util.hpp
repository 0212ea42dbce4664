#pragma once
#include <gtest/gtest.h>

#include "voxflow/gl/context.hpp"

namespace voxflow::test {

// Both headless backends run in the tests.
class BothBackends : public ::testing::TestWithParam<gl::Backend> {};

inline std::string backendName(const ::testing::TestParamInfo<gl::Backend>& p) {
  return gl::toString(p.param);
}

#define VOXFLOW_INSTANTIATE_BACKENDS(Suite)                                                        \
  INSTANTIATE_TEST_SUITE_P(                                                                        \
      Backends, Suite, ::testing::Values(voxflow::gl::Backend::Egl, voxflow::gl::Backend::OSMesa), \
      voxflow::test::backendName)

}  // namespace voxflow::test

#include <gtest/gtest.h>

#include "core/mock_processors.hpp"
#include "register_processors.hpp"
#include "voxflow/gl/shader.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  voxflow::registerBuiltinProcessors();
  voxflow::gl::setStrictUniforms(true);  // a uniform name no shader declares is an error
  voxflow::test::registerMockProcessors();
  return RUN_ALL_TESTS();
}

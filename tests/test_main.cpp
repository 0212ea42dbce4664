#include <gtest/gtest.h>

#include "core/mock_processors.hpp"
#include "register_processors.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  voxflow::registerBuiltinProcessors();
  voxflow::test::registerMockProcessors();
  return RUN_ALL_TESTS();
}

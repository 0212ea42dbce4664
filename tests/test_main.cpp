#include <gtest/gtest.h>

#include "register_processors.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  voxflow::registerBuiltinProcessors();
  return RUN_ALL_TESTS();
}

// Writes the seed corpus (fuzz_inputs.hpp) for `make fuzz`: write_seeds OUT_DIR SOURCE_DIR.
#include <iostream>

#include "fuzz_inputs.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: voxflow_fuzz_seeds OUT_DIR SOURCE_DIR\n";
    return 2;
  }
  try {
    const int n = voxflow::fuzz::writeSeedCorpus(argv[1], argv[2]);
    std::cout << "wrote " << n << " seed inputs to " << argv[1] << "\n";
  } catch (const std::exception& e) {
    std::cerr << "voxflow_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

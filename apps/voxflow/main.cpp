#include <iostream>

#include "cli.hpp"
#include "voxflow/core/output_file.hpp"

int main(int argc, char** argv) {
  // Ctrl-C or a kill removes the temporary of an output being written (output_file.hpp).
  voxflow::installTemporaryFileCleanup();
  std::vector<std::string> args(argv + 1, argv + argc);
  return voxflow::cli::run(args, std::cout, std::cerr);
}

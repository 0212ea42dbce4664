// run_workspace WORKSPACE OUTPORT OUT.png [proc.prop=value ...]: a workspace through voxflow's
// C++ API (voxflow::Session), one outport's image written as a PNG.
#include <iostream>

#include "voxflow/core/error.hpp"
#include "voxflow/core/version.hpp"
#include "voxflow/io/image_io.hpp"
#include "voxflow/runtime/session.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: run_workspace WORKSPACE OUTPORT OUT.png [proc.prop=value ...]\n";
    return 2;
  }
  try {
    voxflow::Session session;
    auto network = session.load(argv[1]);
    for (int i = 4; i < argc; ++i) voxflow::Session::set(*network, argv[i]);
    const auto image = session.image(*network, argv[2]);
    voxflow::io::writeImage(*image, argv[3]);
    std::cout << "voxflow " << VOXFLOW_VERSION << ", " << session.glDescription() << ": "
              << image->size().x << " x " << image->size().y << " -> " << argv[3] << "\n";
    return 0;
  } catch (const voxflow::Error& e) {
    std::cerr << "run_workspace: " << e.what() << "\n";
    return 1;
  }
}

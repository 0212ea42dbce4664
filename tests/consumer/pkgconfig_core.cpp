// Built with nothing but `pkg-config --cflags --libs voxflow-core` (tests/consumer/run.sh): the
// core library's version and a transfer function evaluated through it.
#include <iostream>

#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/version.hpp"

int main() {
  const voxflow::TransferFunction tf({{0.0, {0, 0, 0, 0}}, {1.0, {1, 1, 1, 1}}});
  std::cout << "voxflow-core " << VOXFLOW_VERSION << ": tf(0.5).a = " << tf.evaluate(0.5).a << "\n";
  return tf.evaluate(0.5).a > 0.49 && tf.evaluate(0.5).a < 0.51 ? 0 : 1;
}

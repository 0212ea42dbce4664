#include "voxflow/core/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "voxflow/core/error.hpp"

namespace voxflow {

namespace {
bool inUnit(double v) {
  return std::isfinite(v) && v >= 0.0 && v <= 1.0;
}
}  // namespace

TransferFunction::TransferFunction(std::vector<TFPoint> points) : points_(std::move(points)) {
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const TFPoint& p = points_[i];
    if (!inUnit(p.value)) {
      throw Error("transfer function point " + std::to_string(i) + ": value " +
                  std::to_string(p.value) + " is outside [0, 1]");
    }
    for (int c = 0; c < 4; ++c) {
      if (!inUnit(p.color[c])) {
        throw Error("transfer function point " + std::to_string(i) + ": colour component " +
                    std::to_string(c) + " = " + std::to_string(p.color[c]) + " is outside [0, 1]");
      }
    }
  }
  std::stable_sort(points_.begin(), points_.end(),
                   [](const TFPoint& a, const TFPoint& b) { return a.value < b.value; });
}

glm::dvec4 TransferFunction::evaluate(double v) const {
  if (points_.empty()) return glm::dvec4(0.0);
  if (v <= points_.front().value) return points_.front().color;
  if (v >= points_.back().value) return points_.back().color;
  auto hi = std::upper_bound(points_.begin(), points_.end(), v,
                             [](double x, const TFPoint& p) { return x < p.value; });
  auto lo = hi - 1;
  const double w = hi->value - lo->value;
  const double t = w > 0.0 ? (v - lo->value) / w : 1.0;
  return glm::mix(lo->color, hi->color, t);
}

std::vector<glm::vec4> TransferFunction::opticalDepthLut(int size) const {
  std::vector<glm::vec4> lut(static_cast<std::size_t>(std::max(size, 2)));
  const double n = static_cast<double>(lut.size() - 1);
  for (std::size_t i = 0; i < lut.size(); ++i) {
    const glm::dvec4 c = evaluate(static_cast<double>(i) / n);
    const double depth = c.a >= 1.0 ? kOpaqueDepth : -std::log1p(-c.a);
    lut[i] = glm::vec4(glm::vec3(c), static_cast<float>(std::min<double>(depth, kOpaqueDepth)));
  }
  return lut;
}

bool TransferFunction::contributes(double lo, double hi) const {
  if (points_.empty()) return false;
  if (evaluate(lo).a > 0.0 || evaluate(hi).a > 0.0) return true;
  for (const TFPoint& p : points_) {
    if (p.value > lo && p.value < hi && p.color.a > 0.0) return true;
  }
  return false;
}

TransferFunction defaultTransferFunction() {
  return TransferFunction({{0.0, {0.0, 0.0, 0.0, 0.0}},
                           {0.25, {0.1, 0.3, 0.9, 0.0}},
                           {0.5, {0.9, 0.6, 0.2, 0.15}},
                           {1.0, {1.0, 1.0, 0.9, 0.6}}});
}

}  // namespace voxflow

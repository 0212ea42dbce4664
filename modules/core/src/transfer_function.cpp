#include "voxflow/core/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "voxflow/core/error.hpp"

namespace voxflow {

namespace {
// The piecewise-linear function of `points` (sorted) at x, constant beyond its ends.
glm::dvec4 interpolate(const std::vector<TFPoint>& points, double x) {
  if (points.empty()) return glm::dvec4(0.0);
  if (x <= points.front().value) return points.front().color;
  if (x >= points.back().value) return points.back().color;
  auto hi = std::upper_bound(points.begin(), points.end(), x,
                             [](double v, const TFPoint& p) { return v < p.value; });
  auto lo = hi - 1;
  const double w = hi->value - lo->value;
  const double t = w > 0.0 ? (x - lo->value) / w : 1.0;
  return glm::mix(lo->color, hi->color, t);
}

bool inUnit(double v) {
  return std::isfinite(v) && v >= 0.0 && v <= 1.0;
}
}  // namespace

TransferFunction::TransferFunction(std::vector<TFPoint> points, TFUnits units)
    : points_(std::move(points)), units_(units) {
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const TFPoint& p = points_[i];
    if (units_ == TFUnits::Data && !std::isfinite(p.value)) {
      throw Error("transfer function point " + std::to_string(i) + ": data value " +
                  std::to_string(p.value) + " is not finite");
    }
    if (units_ == TFUnits::Normalised && !inUnit(p.value)) {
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

void TransferFunction::requireNormalised(const char* what) const {
  if (units_ == TFUnits::Data) {
    throw Error(std::string("a transfer function in data units must be resolved for the "
                            "volume's value range before ") +
                what + " (TransferFunction::normalisedFor)");
  }
}

TransferFunction TransferFunction::normalisedFor(double lo, double hi) const {
  if (units_ == TFUnits::Normalised) return *this;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    throw Error("a transfer function in data units needs a value range with min < max, got [" +
                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  auto at = [&](double x) { return interpolate(points_, x); };
  std::vector<TFPoint> out;
  if (points_.empty()) return TransferFunction(out);
  const double span = hi - lo;
  out.push_back({0.0, at(lo)});
  for (const TFPoint& p : points_) {
    const double t = (p.value - lo) / span;
    if (t > 0.0 && t < 1.0) out.push_back({t, p.color});
  }
  out.push_back({1.0, at(hi)});
  return TransferFunction(std::move(out));
}

glm::dvec4 TransferFunction::evaluate(double v) const {
  requireNormalised("it is evaluated");
  return interpolate(points_, v);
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
  requireNormalised("it is classified");
  if (points_.empty()) return false;
  if (evaluate(lo).a > 0.0 || evaluate(hi).a > 0.0) return true;
  for (const TFPoint& p : points_) {
    if (p.value > lo && p.value < hi && p.color.a > 0.0) return true;
  }
  return false;
}

namespace {

// Integrals over a stretch of values, kept apart by kind so prefix differences stay exact:
// optical depth and depth-weighted colour where alpha < 1, and length and colour where alpha is
// 1 (infinite depth).
struct RangeIntegral {
  double depth = 0.0;
  glm::dvec3 colorDepth{0.0};
  double opaqueLength = 0.0;
  glm::dvec3 opaqueColor{0.0};
  RangeIntegral& operator+=(const RangeIntegral& o) {
    depth += o.depth;
    colorDepth += o.colorDepth;
    opaqueLength += o.opaqueLength;
    opaqueColor += o.opaqueColor;
    return *this;
  }
  RangeIntegral operator-(const RangeIntegral& o) const {
    return {depth - o.depth, colorDepth - o.colorDepth, opaqueLength - o.opaqueLength,
            opaqueColor - o.opaqueColor};
  }
};

// w - w ln w and w^2/4 - w^2 ln(w) / 2: antiderivatives of -ln w and -w ln w, both 0 at w = 0.
double g1(double w) {
  return w > 0.0 ? w - w * std::log(w) : 0.0;
}
double g2(double w) {
  return w > 0.0 ? 0.25 * w * w - 0.5 * w * w * std::log(w) : 0.0;
}

// The integrals over a stretch of length `len` along which alpha and colour run linearly from
// (ap, cp) to (aq, cq).
RangeIntegral linearPiece(double len, double ap, double aq, const glm::dvec3& cp,
                          const glm::dvec3& cq) {
  RangeIntegral r;
  if (!(len > 0.0)) return r;
  if (ap >= 1.0 && aq >= 1.0) {
    r.opaqueLength = len;
    r.opaqueColor = 0.5 * len * (cp + cq);
    return r;
  }
  const double wp = 1.0 - ap, wq = 1.0 - aq, dw = wq - wp;
  double i1 = 0.0;
  glm::dvec3 ic(0.0);
  if (std::abs(dw) <= 0.25 * std::max(wp, wq)) {
    // ln w varies gently: 5-point Gauss-Legendre is exact to ~1e-12 and, unlike the closed
    // form, has no cancellation when the alpha ramp is nearly flat.
    static constexpr double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                    0.5384693101056831, 0.9061798459386640};
    static constexpr double wgt[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                      0.4786286704993665, 0.2369268850561891};
    for (int k = 0; k < 5; ++k) {
      const double u = 0.5 * (x[k] + 1.0);
      const double tau = -std::log(wp + dw * u);
      i1 += 0.5 * wgt[k] * tau;
      ic += 0.5 * wgt[k] * tau * (cp + (cq - cp) * u);
    }
  } else {
    // Closed form in w = 1 - alpha (|dw| is at least a quarter of w here, so no cancellation);
    // a ramp reaching alpha = 1 at one end has a finite, logarithmically singular integral.
    const glm::dvec3 b = (cq - cp) / dw;
    const glm::dvec3 a = cp - b * wp;
    const double d1 = g1(wq) - g1(wp), d2 = g2(wq) - g2(wp);
    i1 = d1 / dw;
    ic = (a * d1 + b * d2) / dw;
  }
  r.depth = len * i1;
  r.colorDepth = len * ic;
  return r;
}

// The integrals of the transfer function over [lo, hi], lo <= hi, piece by piece.
RangeIntegral integrateRange(const std::vector<TFPoint>& pts, double lo, double hi) {
  RangeIntegral r;
  if (pts.empty() || !(hi > lo)) return r;
  const TFPoint& first = pts.front();
  const TFPoint& last = pts.back();
  // Constant beyond the ends.
  if (lo < first.value) {
    const double e = std::min(hi, first.value);
    r += linearPiece(e - lo, first.color.a, first.color.a, glm::dvec3(first.color),
                     glm::dvec3(first.color));
  }
  if (hi > last.value) {
    const double b = std::max(lo, last.value);
    r += linearPiece(hi - b, last.color.a, last.color.a, glm::dvec3(last.color),
                     glm::dvec3(last.color));
  }
  // The pieces overlapping [lo, hi]: from the last point at or below lo (binary search, this
  // runs once per reference sample) to the first at or above hi.
  auto start = std::upper_bound(pts.begin(), pts.end(), lo,
                                [](double x, const TFPoint& p) { return x < p.value; });
  const std::size_t firstPiece =
      start == pts.begin() ? 0 : static_cast<std::size_t>(start - pts.begin()) - 1;
  for (std::size_t i = firstPiece; i + 1 < pts.size() && pts[i].value < hi; ++i) {
    const TFPoint& p0 = pts[i];
    const TFPoint& p1 = pts[i + 1];
    const double a = std::max(lo, p0.value), b = std::min(hi, p1.value);
    if (!(b > a)) continue;
    const double w = p1.value - p0.value;  // > 0 since b > a
    const glm::dvec4 ca = glm::mix(p0.color, p1.color, (a - p0.value) / w);
    const glm::dvec4 cb = glm::mix(p0.color, p1.color, (b - p0.value) / w);
    r += linearPiece(b - a, ca.a, cb.a, glm::dvec3(ca), glm::dvec3(cb));
  }
  return r;
}

TransferFunction::Segment pointClass(const TransferFunction& tf, double v) {
  const glm::dvec4 c = tf.evaluate(v);
  const double depth = c.a >= 1.0 ? TransferFunction::kOpaqueDepth : -std::log1p(-c.a);
  return {glm::dvec3(c), std::min<double>(depth, TransferFunction::kOpaqueDepth)};
}

TransferFunction::Segment meanOf(const RangeIntegral& r, double len, const glm::dvec3& fallback) {
  TransferFunction::Segment s;
  if (r.opaqueLength > 1e-12 * len) {
    s.depth = TransferFunction::kOpaqueDepth;
    s.color = r.opaqueColor / r.opaqueLength;
    return s;
  }
  s.depth = std::min<double>(std::max(r.depth, 0.0) / len, TransferFunction::kOpaqueDepth);
  s.color = r.depth > 0.0 ? glm::clamp(r.colorDepth / r.depth, 0.0, 1.0) : fallback;
  return s;
}
}  // namespace

TransferFunction::Segment TransferFunction::integrateSegment(double front, double back) const {
  requireNormalised("it is integrated");
  if (points_.empty()) return {};
  const double lo = std::min(front, back), hi = std::max(front, back);
  if (!(hi > lo)) return pointClass(*this, lo);
  return meanOf(integrateRange(points_, lo, hi), hi - lo, glm::dvec3(evaluate(0.5 * (lo + hi))));
}

std::vector<glm::dvec4> TransferFunction::prefixIntegrals(int size) const {
  requireNormalised("it is integrated");
  const std::size_t n = static_cast<std::size_t>(std::max(size, 2));
  const double step = 1.0 / static_cast<double>(n - 1);
  std::vector<glm::dvec4> out(2 * n, glm::dvec4(0.0));
  RangeIntegral sum;
  for (std::size_t i = 1; i < n; ++i) {
    sum +=
        integrateRange(points_, static_cast<double>(i - 1) * step, static_cast<double>(i) * step);
    out[2 * i] = glm::dvec4(sum.colorDepth, sum.depth);
    out[2 * i + 1] = glm::dvec4(sum.opaqueColor, sum.opaqueLength);
  }
  return out;
}

bool TransferFunction::hasOpaqueInterval() const {
  requireNormalised("it is classified");
  for (std::size_t i = 1; i < points_.size(); ++i) {
    if (points_[i - 1].color.a >= 1.0 && points_[i].color.a >= 1.0 &&
        points_[i].value > points_[i - 1].value) {
      return true;
    }
  }
  return !points_.empty() && (points_.front().color.a >= 1.0 || points_.back().color.a >= 1.0);
}

TransferFunction defaultTransferFunction() {
  return TransferFunction({{0.0, {0.0, 0.0, 0.0, 0.0}},
                           {0.25, {0.1, 0.3, 0.9, 0.0}},
                           {0.5, {0.9, 0.6, 0.2, 0.15}},
                           {1.0, {1.0, 1.0, 0.9, 0.6}}});
}

}  // namespace voxflow

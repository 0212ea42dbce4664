#pragma once
// 1D piecewise-linear RGBA transfer function over normalised value [0,1] (docs/conventions.md §2,
// §5). Alpha is opacity per reference length (one voxel of the smallest spacing).
#include <vector>

#include <glm/glm.hpp>

namespace voxflow {

struct TFPoint {
  double value = 0.0;     // position in [0,1], or a data value for a function in data units
  glm::dvec4 color{0.0};  // straight (not premultiplied) RGB and alpha, each in [0,1]
  bool operator==(const TFPoint&) const = default;
};

// Where the points lie: on the normalised value (the volume's value range mapped to [0,1]), or
// at data values (CT numbers, label indices), resolved for a volume with normalisedFor.
enum class TFUnits { Normalised, Data };

class TransferFunction {
 public:
  TransferFunction() = default;
  // Points are sorted by value; throws voxflow::Error if a colour is outside [0,1], a value is
  // not finite, or (normalised units) a value is outside [0,1].
  explicit TransferFunction(std::vector<TFPoint> points, TFUnits units = TFUnits::Normalised);

  const std::vector<TFPoint>& points() const { return points_; }
  TFUnits units() const { return units_; }
  // This function on the normalised value of a volume whose value range is [lo, hi]: data
  // values v become (v - lo) / (hi - lo), and the piecewise-linear function is cut exactly at
  // 0 and 1 (it is constant beyond its ends). A normalised function is returned unchanged.
  // Every evaluation below needs normalised units (a function in data units throws), so a
  // consumer that forgot to resolve it fails instead of rendering the wrong picture.
  TransferFunction normalisedFor(double lo, double hi) const;
  // Colour and alpha at normalised value v (constant beyond the first and last point; zero
  // everywhere if there are no points).
  glm::dvec4 evaluate(double v) const;
  // LUT of `size` entries at values i / (size - 1), so both ends are exact. RGB is the colour; A is
  // the optical depth per reference length, -ln(1 - alpha), computed in double and capped at
  // kOpaqueDepth for alpha = 1 (docs/conventions.md §5: never sigma*dt).
  std::vector<glm::vec4> opticalDepthLut(int size) const;
  // True where alpha > 0 anywhere in [lo, hi] of normalised value.
  bool contributes(double lo, double hi) const;

  // Pre-integrated classification (Engel, Kraus & Ertl 2001; docs/accuracy.md): a ray segment
  // along which the normalised value runs linearly from `front` to `back` is classified by the
  // exact integrals of the piecewise-linear transfer function over [front, back] (constant
  // beyond its ends): `depth` is the mean optical depth per reference length, -ln(1 - alpha)
  // averaged over the values, and `color` the depth-weighted mean colour. Values where alpha
  // is 1 over an interval make the segment opaque (depth kOpaqueDepth, colour their mean).
  // front == back is the point classification of that value.
  struct Segment {
    glm::dvec3 color{0.0};
    double depth = 0.0;
  };
  Segment integrateSegment(double front, double back) const;
  // Prefix integrals over [0, i / (size - 1)], two per value i: (integral of colour * tau,
  // integral of tau) and (integral of the colour over opaque stretches, their length), in double
  // so that the GL casters can difference them for any segment (docs/accuracy.md).
  std::vector<glm::dvec4> prefixIntegrals(int size) const;
  // True where alpha is 1 over an interval (or at an end, which the function keeps beyond it):
  // segments there are opaque, and prefixIntegrals' opaque part is needed.
  bool hasOpaqueInterval() const;

  static constexpr float kOpaqueDepth = 1.0e30f;

  bool operator==(const TransferFunction&) const = default;

 private:
  void requireNormalised(const char* what) const;

  std::vector<TFPoint> points_;
  TFUnits units_ = TFUnits::Normalised;
};

// The default of the processors' transfer-function properties: transparent below 0.25, then
// blue to orange to white with rising opacity.
TransferFunction defaultTransferFunction();

}  // namespace voxflow

#include "voxflow/reference/reference_renderer.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "voxflow/core/error.hpp"

namespace voxflow::reference {

namespace {
template <class T>
double voxelAt(const std::byte* data, std::size_t i) {
  T value;
  std::memcpy(&value, data + i * sizeof(T), sizeof(T));
  return static_cast<double>(value);
}

template <class T>
double trilinearTyped(const Volume& v, const glm::dvec3& p) {
  const glm::ivec3 d = v.dimensions();
  glm::dvec3 x = p * glm::dvec3(d) - 0.5;
  x = glm::clamp(x, glm::dvec3(0.0), glm::dvec3(d - 1));
  const glm::ivec3 i0 = glm::ivec3(glm::floor(x));
  const glm::ivec3 i1 = glm::min(i0 + 1, d - 1);
  const glm::dvec3 f = x - glm::dvec3(i0);
  const std::size_t sx = 1, sy = static_cast<std::size_t>(d.x),
                    sz = sy * static_cast<std::size_t>(d.y);
  const std::byte* data = v.data();
  double r = 0.0, invalid = 0.0;
  for (int c = 0; c < 8; ++c) {
    const double w =
        ((c & 1) ? f.x : 1 - f.x) * ((c & 2) ? f.y : 1 - f.y) * ((c & 4) ? f.z : 1 - f.z);
    if (w == 0.0) continue;
    const std::size_t index = sx * static_cast<std::size_t>((c & 1) ? i1.x : i0.x) +
                              sy * static_cast<std::size_t>((c & 2) ? i1.y : i0.y) +
                              sz * static_cast<std::size_t>((c & 4) ? i1.z : i0.z);
    const double value = voxelAt<T>(data, index);
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) {
        invalid += w;
        continue;
      }
    }
    r += w * value;
  }
  // Non-finite voxels are transparent: a sample that leans on them by more than half an 8-bit
  // filtering weight is skipped (NaN); a lighter touch renormalises over the valid voxels. The
  // GL ray casters do the same with a validity channel (see gl::VolumeTexture).
  if (invalid > kInvalidWeightLimit) return std::numeric_limits<double>::quiet_NaN();
  return invalid > 0.0 ? r / (1.0 - invalid) : r;
}
}  // namespace

double sampleTrilinear(const Volume& v, const glm::dvec3& p) {
  switch (v.format()) {
    case VoxelFormat::U8:
      return trilinearTyped<std::uint8_t>(v, p);
    case VoxelFormat::U16:
      return trilinearTyped<std::uint16_t>(v, p);
    case VoxelFormat::I16:
      return trilinearTyped<std::int16_t>(v, p);
    case VoxelFormat::F32:
      return trilinearTyped<float>(v, p);
  }
  return 0.0;
}

double sampleNearest(const Volume& v, const glm::dvec3& p) {
  const glm::ivec3 n = v.dimensions();
  glm::ivec3 i;
  for (int a = 0; a < 3; ++a) {
    i[a] = std::clamp(static_cast<int>(std::floor(p[a] * n[a])), 0, n[a] - 1);
  }
  return v.voxelAsDouble(i.x, i.y, i.z);
}

namespace {

struct Scene {
  const Volume& vol;
  const RenderDescription& desc;
  glm::dmat4 worldToTexture;
  glm::dmat4 textureToWorld;
  glm::dmat3 gradientToWorld;
  glm::dvec3 voxelStep;
  double dt;
  double stepRatio;
  double valueMin;
  double valueWidth;
  double aspect;
};

double normalised(const Scene& s, const glm::dvec3& p) {
  const double v = s.desc.nearestSampling ? sampleNearest(s.vol, p) : sampleTrilinear(s.vol, p);
  return (v - s.valueMin) / s.valueWidth;
}

// A colour volume's colour at p (texture space), sampled as the scalar is: trilinear on voxel
// centres (clamped at the border), or the nearest voxel's.
glm::dvec3 colourAt(const Scene& s, const glm::dvec3& p) {
  const Volume& v = s.vol;
  const glm::ivec3 d = v.dimensions();
  auto index = [&](glm::ivec3 i) {
    return (static_cast<std::size_t>(i.z) * static_cast<std::size_t>(d.y) +
            static_cast<std::size_t>(i.y)) *
               static_cast<std::size_t>(d.x) +
           static_cast<std::size_t>(i.x);
  };
  if (s.desc.nearestSampling) {
    glm::ivec3 i;
    for (int a = 0; a < 3; ++a)
      i[a] = std::clamp(static_cast<int>(std::floor(p[a] * d[a])), 0, d[a] - 1);
    return v.colourAt(index(i));
  }
  const glm::dvec3 x = glm::clamp(p * glm::dvec3(d) - 0.5, glm::dvec3(0.0), glm::dvec3(d - 1));
  const glm::ivec3 i0 = glm::ivec3(glm::floor(x));
  const glm::ivec3 i1 = glm::min(i0 + 1, d - 1);
  const glm::dvec3 f = x - glm::dvec3(i0);
  glm::dvec3 c(0.0);
  for (int k = 0; k < 8; ++k) {
    const double w =
        ((k & 1) ? f.x : 1 - f.x) * ((k & 2) ? f.y : 1 - f.y) * ((k & 4) ? f.z : 1 - f.z);
    if (w == 0.0) continue;
    c += w *
         v.colourAt(index({(k & 1) ? i1.x : i0.x, (k & 2) ? i1.y : i0.y, (k & 4) ? i1.z : i0.z}));
  }
  return c;
}

// The segment's colour: the transfer function's, or a colour volume's at `p` (its middle).
TransferFunction::Segment coloured(const Scene& s, TransferFunction::Segment seg,
                                   const glm::dvec3& p) {
  if (s.vol.hasColour()) seg.color = colourAt(s, p);
  return seg;
}

// The headlight at p as colour * scale + add (Blinn-Phong is affine in the colour).
struct Lighting {
  double scale = 1.0;
  double add = 0.0;
  glm::dvec3 apply(const glm::dvec3& color) const { return color * scale + add; }
};

Lighting lightingAt(const Scene& s, const glm::dvec3& p, const glm::dvec3& toEye) {
  glm::dvec3 g;
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 e(0.0);
    e[a] = s.voxelStep[a];
    g[a] = (normalised(s, p + e) - normalised(s, p - e)) / (2.0 * s.voxelStep[a]);
  }
  g = s.gradientToWorld * g;
  const double len = glm::length(g);
  if (!(len > 1e-6)) return {};  // zero (or NaN) gradient: unlit
  // The headlight sits at the ray's origin: towards the eye is back along the ray, which holds
  // for perspective, orthographic and sheared light-field views alike.
  const double ndotl = std::abs(glm::dot(-g / len, toEye));
  const ShadingParameters& sh = s.desc.shading;
  return {sh.ambient + sh.diffuse * ndotl, sh.specular * std::pow(ndotl, sh.shininess)};
}

glm::dvec3 shade(const Scene& s, const glm::dvec3& color, const glm::dvec3& p,
                 const glm::dvec3& toEye) {
  return lightingAt(s, p, toEye).apply(color);
}

// Composites `seg` over `length` (world units) behind acc; true once the ray may stop.
bool compositeSegment(const Scene& s, const TransferFunction::Segment& seg, double length,
                      const Lighting& light, const ReferenceOptions& opt, glm::dvec4& acc) {
  const double alpha = -std::expm1(-seg.depth * s.stepRatio * length / s.dt);
  const double w = (1.0 - acc.a) * alpha;
  acc += glm::dvec4(light.apply(seg.color) * w, w);
  return acc.a >= opt.ertThreshold;
}

// The stretch [ta, tb] of the ray o + t d, from value `front` to `back` (neither NaN), following
// the trilinear field (FieldRefinement; the GL casters' refinedSpan in glsl/lib/raycasting.glsl
// does the same in float with a table): cut at the cell faces, each piece split into 3m chords
// by the curvature of its cubic, shaded once at the stretch's middle. True once the ray may stop.
bool integrateRefined(const Scene& s, const glm::dvec3& o, const glm::dvec3& d, double ta,
                      double tb, double front, double back, const glm::dvec3& toEye,
                      const ReferenceOptions& opt, glm::dvec4& acc) {
  const TransferFunction& tf = s.desc.transferFunction;
  const FieldRefinement& r = opt.refinement;
  const glm::dvec3 dims(s.vol.dimensions());
  const glm::dvec3 pa = o + ta * d, pb = o + tb * d;
  const glm::dvec3 ua = pa * dims - 0.5, du = pb * dims - 0.5 - ua;
  glm::dvec3 next(2.0), delta(2.0);
  for (int a = 0; a < 3; ++a) {
    if (du[a] > 0.0) {
      next[a] = (std::floor(ua[a]) + 1.0 - ua[a]) / du[a];
      delta[a] = 1.0 / du[a];
    } else if (du[a] < 0.0) {
      next[a] = (std::ceil(ua[a]) - 1.0 - ua[a]) / du[a];
      delta[a] = -1.0 / du[a];
    }
  }
  auto at = [&](double u) { return normalised(s, pa + u * (pb - pa)); };
  bool lit = false;
  Lighting light;
  double prev = front;
  double sFrom = 0.0;
  for (int piece = 0; piece < 8 && sFrom < 1.0; ++piece) {
    const double sTo = piece == 7 ? 1.0 : std::min({next.x, next.y, next.z, 1.0});
    for (int a = 0; a < 3; ++a) {
      if (next[a] <= sTo) next[a] += delta[a];
    }
    const double v0 = prev;
    const double v1 = at(sFrom + (sTo - sFrom) / 3.0);
    const double v2 = at(sFrom + 2.0 * (sTo - sFrom) / 3.0);
    const double v3 = sTo >= 1.0 ? back : at(sTo);
    const double c1 = 9.0 * (v0 - 2.0 * v1 + v2), c2 = 9.0 * (v1 - 2.0 * v2 + v3);
    const double curvature = std::max(std::abs(2.0 * c1 - c2), std::abs(2.0 * c2 - c1));
    int m = 0;
    if (curvature > 8.0 * r.tolerance && !std::isnan(curvature)) {
      const double lowest = std::min({v0, v1, v2, v3}) - curvature / 72.0;
      const double highest = std::max({v0, v1, v2, v3}) + curvature / 72.0;
      if (tf.integrateSegment(lowest, highest).depth > 0.0) {
        m = std::clamp(
            static_cast<int>(std::ceil(std::sqrt(curvature / (8.0 * r.tolerance)) / 3.0)), 1,
            std::max(r.maxChords / 3, 1));
      }
    }
    const int k = m == 0 ? 1 : 3 * m;
    const double length = (tb - ta) * (sTo - sFrom) / k;
    for (int j = 1; j <= k; ++j) {
      const double v = j == k       ? v3
                       : j == m     ? v1
                       : j == 2 * m ? v2
                                    : at(sFrom + (sTo - sFrom) * j / k);
      const double from = std::isnan(prev) ? v : prev;
      prev = v;
      if (std::isnan(v)) continue;
      const TransferFunction::Segment seg =
          coloured(s, tf.integrateSegment(from, v), 0.5 * (pa + pb));
      if (!(seg.depth > 0.0)) continue;
      if (s.desc.shading.enabled && !lit) {
        light = lightingAt(s, 0.5 * (pa + pb), toEye);
        lit = true;
      }
      if (compositeSegment(s, seg, length, light, opt, acc)) return true;
    }
    sFrom = sTo;
  }
  return false;
}

// Pre-integrated: the segments between the box entry t0, every sample t_k = k dt inside, and
// the exit t1, each with the value running linearly between its ends (NaN at the front takes
// the back's), classified by the transfer function's exact integral over that range, and shaded
// at its midpoint (refined: following the trilinear field, integrateRefined). The whole [t0, t1] is
// integrated, the partial first and last segments too, so the sum converges at second order in dt
// even where the volume's border is visible.
void integrateSegments(const Scene& s, const glm::dvec3& o, const glm::dvec3& d, double t0,
                       double t1, double kFirst, double kLast, const glm::dvec3& toEye,
                       const ReferenceOptions& opt, glm::dvec4& acc) {
  double tFront = t0;
  double front = normalised(s, o + t0 * d);
  // Nearest sampling is piecewise constant: there is no cubic to follow.
  const bool refine = opt.refinement.enabled() && !s.desc.nearestSampling;
  for (double k = kFirst;; k += 1.0) {
    const double t = k <= kLast ? k * s.dt : t1;
    if (t > tFront) {
      const double v = normalised(s, o + t * d);
      const double f = std::isnan(front) ? v : front;
      if (refine && !std::isnan(front) && !std::isnan(v)) {
        if (integrateRefined(s, o, d, tFront, t, front, v, toEye, opt, acc)) return;
      } else if (!std::isnan(v)) {
        const TransferFunction::Segment seg = coloured(
            s, s.desc.transferFunction.integrateSegment(f, v), o + (0.5 * (t + tFront)) * d);
        if (seg.depth > 0.0) {
          const Lighting light = s.desc.shading.enabled
                                     ? lightingAt(s, o + (0.5 * (t + tFront)) * d, toEye)
                                     : Lighting{};
          if (compositeSegment(s, seg, t - tFront, light, opt, acc)) return;
        }
      }
      front = v;
      tFront = t;
    }
    if (k > kLast) return;
  }
}

glm::dvec4 renderPixel(const Scene& s, int x, int y, const ReferenceOptions& opt) {
  // The pixel's view: the whole image, or its tile of a multi-view layout.
  const Camera* cam = &s.desc.camera;
  glm::ivec2 size = s.desc.imageSize;
  double aspect = s.aspect;
  if (const ViewLayout* l = s.desc.views.get()) {
    const int v = l->viewAt({x, y});
    cam = &l->cameras[static_cast<std::size_t>(v)];
    const glm::ivec2 origin = l->tileOrigin(v);
    x -= origin.x;
    y -= origin.y;
    size = l->tileSize;
    aspect = l->aspect();
  }
  const auto ray = cam->ray((x + 0.5) / size.x * 2.0 - 1.0, (y + 0.5) / size.y * 2.0 - 1.0, aspect);
  const glm::dvec3 toEye = -ray.direction;
  const glm::dvec3 o(s.worldToTexture * glm::dvec4(ray.origin, 1.0));
  const glm::dvec3 d(s.worldToTexture * glm::dvec4(ray.direction, 0.0));
  double t0 = ray.tNear, t1 = ray.tFar;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < 0.0 || o[a] > 1.0) t1 = -1.0;
    } else {
      const double ta = -o[a] / d[a], tb = (1.0 - o[a]) / d[a];
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
  }
  glm::dvec4 acc(0.0);
  if (t1 > t0 && t1 > 0.0) {
    const double kFirst = std::ceil(t0 / s.dt);
    const double kLast = std::floor(t1 / s.dt);
    if (opt.classification == Classification::PreIntegrated) {
      integrateSegments(s, o, d, std::max(t0, 0.0), t1, kFirst, kLast, toEye, opt, acc);
    } else {
      for (double k = kFirst; k <= kLast; k += 1.0) {
        const glm::dvec3 p = o + (k * s.dt) * d;
        const double v = normalised(s, p);
        if (std::isnan(v)) continue;
        const glm::dvec4 c = s.desc.transferFunction.evaluate(v);
        if (c.a <= 0.0) continue;
        const double alpha = c.a >= 1.0 ? 1.0 : -std::expm1(std::log1p(-c.a) * s.stepRatio);
        glm::dvec3 color = s.vol.hasColour() ? colourAt(s, p) : glm::dvec3(c);
        if (s.desc.shading.enabled) color = shade(s, color, p, toEye);
        const double w = (1.0 - acc.a) * alpha;
        acc += glm::dvec4(color * w, w);
        if (acc.a >= opt.ertThreshold) break;
      }
    }
  }
  const glm::dvec4 bg = s.desc.background;
  acc += (1.0 - acc.a) * glm::dvec4(glm::dvec3(bg) * bg.a, bg.a);
  return acc;
}

}  // namespace

std::vector<double> renderReference(const RenderDescription& desc, const ReferenceOptions& opt) {
  if (!desc.volume) throw Error("the reference renderer needs a volume");
  if (!(opt.samplingRate > 0.0) || !std::isfinite(opt.samplingRate)) {
    throw Error("reference sampling rate must be positive");
  }
  if (opt.refinement.enabled() && !(opt.refinement.tolerance > 0.0)) {
    throw Error("reference refinement needs a tolerance > 0");
  }
  desc.camera.validate();
  if (const ViewLayout* l = desc.views.get()) {
    if (l->imageSize() != desc.imageSize ||
        l->cameras.size() != static_cast<std::size_t>(l->viewCount())) {
      throw Error("the reference renderer's view layout does not match its image");
    }
    for (const Camera& c : l->cameras) c.validate();
  }
  const Volume& vol = *desc.volume;
  const ValueRange vr = vol.valueRange();
  Scene s{vol,
          desc,
          glm::inverse(vol.textureToWorld()),
          vol.textureToWorld(),
          glm::transpose(glm::inverse(glm::dmat3(vol.textureToWorld()))),
          1.0 / glm::dvec3(vol.dimensions()),
          vol.referenceLength() / opt.samplingRate,
          1.0 / opt.samplingRate,
          vr.min,
          vr.max > vr.min ? vr.max - vr.min : 1.0,
          static_cast<double>(desc.imageSize.x) / desc.imageSize.y};
  const glm::ivec2 size = desc.imageSize;
  std::vector<double> out(static_cast<std::size_t>(size.x) * size.y * 4);
  std::atomic<int> rowsDone{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, size.y), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) {
      for (int x = 0; x < size.x; ++x) {
        const glm::dvec4 c = renderPixel(s, x, y, opt);
        double* px = &out[(static_cast<std::size_t>(y) * size.x + x) * 4];
        for (int k = 0; k < 4; ++k) px[k] = c[k];
      }
      const int done = ++rowsDone;
      if (opt.progress && (done % 16 == 0 || done == size.y)) {
        opt.progress(static_cast<double>(done) / size.y);
      }
    }
  });
  return out;
}

std::shared_ptr<Image> renderReferenceImage(const RenderDescription& desc,
                                            const ReferenceOptions& opt) {
  const std::vector<double> px = renderReference(desc, opt);
  auto image = std::make_shared<Image>(desc.imageSize, PixelFormat::RGBA32F);
  image->setColor(std::vector<float>(px.begin(), px.end()));
  return image;
}

}  // namespace voxflow::reference

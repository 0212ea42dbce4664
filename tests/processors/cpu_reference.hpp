#pragma once
// A small CPU ray marcher in double precision, written from DESIGN §5 and independent of the
// GLSL code: exact transfer-function evaluation (no LUT), trilinear sampling on voxel centres,
// the global sample phase, exact opacity correction and front-to-back compositing. It stands in
// for the reference-renderer module (issue 3) in the ray caster's image tests.
#include <cmath>
#include <limits>
#include <vector>

#include "voxflow/core/camera.hpp"
#include "voxflow/core/transfer_function.hpp"
#include "voxflow/core/volume.hpp"

namespace voxflow::test {

inline double trilinear(const Volume& v, glm::dvec3 p) {
  const glm::ivec3 d = v.dimensions();
  glm::dvec3 x = p * glm::dvec3(d) - 0.5;
  x = glm::clamp(x, glm::dvec3(0.0), glm::dvec3(d - 1));
  const glm::ivec3 i0 = glm::ivec3(glm::floor(x));
  const glm::ivec3 i1 = glm::min(i0 + 1, d - 1);
  const glm::dvec3 f = x - glm::dvec3(i0);
  double r = 0.0;
  for (int c = 0; c < 8; ++c) {
    const glm::ivec3 idx((c & 1) ? i1.x : i0.x, (c & 2) ? i1.y : i0.y, (c & 4) ? i1.z : i0.z);
    const double w =
        ((c & 1) ? f.x : 1 - f.x) * ((c & 2) ? f.y : 1 - f.y) * ((c & 4) ? f.z : 1 - f.z);
    if (w == 0.0) continue;
    r += w * v.voxelAsDouble(idx.x, idx.y, idx.z);
  }
  return r;
}

struct ReferenceSettings {
  double samplingRate = 2.0;
  double ertThreshold = 0.99;
  glm::dvec4 background{0.0, 0.0, 0.0, 1.0};  // straight RGBA
  bool shading = false;
  glm::dvec4 light{0.3, 0.7, 0.2, 20.0};  // ambient, diffuse, specular, shininess
};

// Premultiplied RGBA, rows bottom-up, like voxflow::Image.
inline std::vector<double> referenceRender(const Volume& vol, const TransferFunction& tf,
                                           const Camera& cam, glm::ivec2 size,
                                           const ReferenceSettings& s) {
  std::vector<double> out(static_cast<std::size_t>(size.x) * size.y * 4);
  const glm::dmat4 w2t = glm::inverse(vol.textureToWorld());
  const double ref = vol.referenceLength();
  const double dt = ref / s.samplingRate;
  const ValueRange vr = vol.valueRange();
  const double width = vr.max > vr.min ? vr.max - vr.min : 1.0;
  const double aspect = static_cast<double>(size.x) / size.y;
  for (int y = 0; y < size.y; ++y) {
    for (int x = 0; x < size.x; ++x) {
      const auto ray = cam.ray((x + 0.5) / size.x * 2 - 1, (y + 0.5) / size.y * 2 - 1, aspect);
      const glm::dvec3 o = glm::dvec3(w2t * glm::dvec4(ray.origin, 1.0));
      const glm::dvec3 d = glm::dvec3(w2t * glm::dvec4(ray.direction, 0.0));
      double t0 = ray.tNear, t1 = ray.tFar;
      for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-300) {
          if (o[a] < 0 || o[a] > 1) t1 = -1;
        } else {
          const double ta = -o[a] / d[a], tb = (1 - o[a]) / d[a];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
      }
      glm::dvec4 acc(0.0);
      if (t1 > t0 && t1 > 0) {
        for (long long k = static_cast<long long>(std::ceil(t0 / dt));
             static_cast<double>(k) * dt <= t1; ++k) {
          const glm::dvec3 p = o + (static_cast<double>(k) * dt) * d;
          const double v = (trilinear(vol, p) - vr.min) / width;
          if (std::isnan(v)) continue;
          glm::dvec4 c = tf.evaluate(v);
          if (c.a <= 0) continue;
          if (s.shading) {
            // Central differences of the normalised value, one voxel apart, in world space.
            const glm::dvec3 h = 1.0 / glm::dvec3(vol.dimensions());
            glm::dvec3 g;
            for (int a = 0; a < 3; ++a) {
              glm::dvec3 e(0.0);
              e[a] = h[a];
              g[a] = (trilinear(vol, p + e) - trilinear(vol, p - e)) / width / (2 * h[a]);
            }
            g = glm::transpose(glm::inverse(glm::dmat3(vol.textureToWorld()))) * g;
            const double len = glm::length(g);
            if (len > 1e-6) {
              const glm::dvec3 pw(vol.textureToWorld() * glm::dvec4(p, 1.0));
              const glm::dvec3 toEye = cam.projection == Projection::Orthographic
                                           ? -cam.forward()
                                           : glm::normalize(cam.lookFrom - pw);
              const double ndotl = std::abs(glm::dot(-g / len, toEye));
              const glm::dvec3 lit = glm::dvec3(c) * (s.light.x + s.light.y * ndotl) +
                                     s.light.z * std::pow(ndotl, s.light.w);
              c = glm::dvec4(lit, c.a);
            }
          }
          const double alpha = c.a >= 1 ? 1.0 : 1.0 - std::exp(std::log1p(-c.a) / s.samplingRate);
          const double wgt = (1 - acc.a) * alpha;
          acc += glm::dvec4(glm::dvec3(c) * wgt, wgt);
          if (acc.a >= s.ertThreshold) break;
        }
      }
      acc += (1 - acc.a) * glm::dvec4(glm::dvec3(s.background) * s.background.a, s.background.a);
      for (int c = 0; c < 4; ++c) out[(static_cast<std::size_t>(y) * size.x + x) * 4 + c] = acc[c];
    }
  }
  return out;
}

}  // namespace voxflow::test

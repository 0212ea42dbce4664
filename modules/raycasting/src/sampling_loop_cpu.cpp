#include "sampling_loop_cpu.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define VOXFLOW_HAVE_X86 1
#endif

namespace voxflow::detail {

namespace {

// One ray of the loop, lane by lane as the shader states it: the reference for the SIMD version
// and the loop on CPUs without AVX2.
void scalarRay(const CpuSamplingLoop& l, int x, int y, float* out) {
  const glm::vec3 dims(l.dims);
  const glm::ivec3 last = l.dims - 1;
  const float px = (static_cast<float>(x) + 0.5f) / static_cast<float>(l.rays.x);
  const float py = (static_cast<float>(y) + 0.5f) / static_cast<float>(l.rays.y);
  glm::vec4 acc(0.0f), carry(0.0f);
  const auto at = [&](int i, int j, int k) {
    return l.values[(static_cast<std::size_t>(k) * l.dims.y + j) * l.dims.x + i];
  };
  for (int s = 0; s < l.samples; ++s) {
    const glm::vec3 p(px, py, (0.5f + static_cast<float>(s)) * l.sampleStep);
    const glm::vec3 u = glm::clamp(p * dims - 0.5f, glm::vec3(0.0f), glm::vec3(last));
    const glm::ivec3 i0 = glm::min(glm::ivec3(glm::floor(u)), last);
    const glm::ivec3 i1 = glm::min(i0 + 1, last);
    const glm::vec3 f = u - glm::vec3(i0);
    const float c00 = at(i0.x, i0.y, i0.z) * (1 - f.x) + at(i1.x, i0.y, i0.z) * f.x;
    const float c10 = at(i0.x, i1.y, i0.z) * (1 - f.x) + at(i1.x, i1.y, i0.z) * f.x;
    const float c01 = at(i0.x, i0.y, i1.z) * (1 - f.x) + at(i1.x, i0.y, i1.z) * f.x;
    const float c11 = at(i0.x, i1.y, i1.z) * (1 - f.x) + at(i1.x, i1.y, i1.z) * f.x;
    const float v = (c00 * (1 - f.y) + c10 * f.y) * (1 - f.z) + (c01 * (1 - f.y) + c11 * f.y) * f.z;
    if (std::isnan(v)) continue;
    const float t = std::clamp(v, 0.0f, 1.0f) * static_cast<float>(l.lutSize - 1);
    const int e = std::min(static_cast<int>(t), l.lutSize - 2);
    const float w = t - static_cast<float>(e);
    const glm::vec4 tf = l.lut[e] * (1 - w) + l.lut[e + 1] * w;
    if (!(tf.a > 0.0f)) continue;
    const float xa = tf.a * l.stepRatio;
    const float alpha = xa < 1.0e-2f
                            ? xa * (1.0f - xa * (0.5f - xa * (1.0f / 6.0f - xa * (1.0f / 24.0f))))
                            : 1.0f - std::exp(-xa);
    const float wgt = (1.0f - acc.a) * alpha;
    const glm::vec4 yv = glm::vec4(glm::vec3(tf) * wgt, wgt) - carry;
    const glm::vec4 sum = acc + yv;
    carry = (sum - acc) - yv;
    acc = sum;
  }
  for (int c = 0; c < 4; ++c) out[c] = acc[c];
}

#ifdef VOXFLOW_HAVE_X86
#define VOXFLOW_AVX2 __attribute__((target("avx2,fma")))

// exp(-x) for x in [0, inf): x clamped to 104 (exp(-104) underflows to 0 in float), split into
// 2^n * exp(r), |r| <= ln2 / 2, exp(r) by its degree-6 Taylor polynomial (relative error
// below 2e-7).
VOXFLOW_AVX2 __m256 expNegative(__m256 x) {
  const __m256 z = _mm256_sub_ps(_mm256_setzero_ps(), _mm256_min_ps(x, _mm256_set1_ps(87.0f)));
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(z, _mm256_set1_ps(1.44269504f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693359375f), z);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.12194440e-4f), r);
  __m256 p = _mm256_set1_ps(1.0f / 720.0f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 120.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 24.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 6.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  const __m256i bits =
      _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(p, _mm256_castsi256_ps(bits));
}

// One axis of the trilinear set-up: the lower and upper voxel and the weight of the upper.
VOXFLOW_AVX2 inline void cellAxis(__m256 p, __m256 dims, __m256 last, __m256i lastIndex,
                                  __m256i& i0, __m256i& i1, __m256& f) {
  const __m256 u = _mm256_min_ps(
      _mm256_max_ps(_mm256_fmsub_ps(p, dims, _mm256_set1_ps(0.5f)), _mm256_setzero_ps()), last);
  i0 = _mm256_min_epi32(_mm256_cvttps_epi32(_mm256_floor_ps(u)), lastIndex);
  i1 = _mm256_min_epi32(_mm256_add_epi32(i0, _mm256_set1_epi32(1)), lastIndex);
  f = _mm256_sub_ps(u, _mm256_cvtepi32_ps(i0));
}

// The two voxels of a row of the cell (offsets r + x0, r + x1) blended by fx.
VOXFLOW_AVX2 inline __m256 cellRow(const float* values, __m256i r, __m256i x0, __m256i x1,
                                   __m256 fx) {
  const __m256 a = _mm256_i32gather_ps(values, _mm256_add_epi32(r, x0), 4);
  const __m256 b = _mm256_i32gather_ps(values, _mm256_add_epi32(r, x1), 4);
  return _mm256_fmadd_ps(_mm256_sub_ps(b, a), fx, a);
}

// Eight neighbouring rays (x0 .. x0 + 7 of row y; lanes past the row's end are masked off),
// each lane doing what scalarRay does.
VOXFLOW_AVX2 void simdRays(const CpuSamplingLoop& l, int x0, int y, float* out) {
  const __m256 lane = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 half = _mm256_set1_ps(0.5f), one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
  const __m256 px = _mm256_div_ps(
      _mm256_add_ps(_mm256_add_ps(_mm256_set1_ps(static_cast<float>(x0)), lane), half),
      _mm256_set1_ps(static_cast<float>(l.rays.x)));
  const __m256 py = _mm256_set1_ps((static_cast<float>(y) + 0.5f) / static_cast<float>(l.rays.y));
  const __m256 dx = _mm256_set1_ps(static_cast<float>(l.dims.x));
  const __m256 dy = _mm256_set1_ps(static_cast<float>(l.dims.y));
  const __m256 dz = _mm256_set1_ps(static_cast<float>(l.dims.z));
  const __m256 lx = _mm256_set1_ps(static_cast<float>(l.dims.x - 1));
  const __m256 ly = _mm256_set1_ps(static_cast<float>(l.dims.y - 1));
  const __m256 lz = _mm256_set1_ps(static_cast<float>(l.dims.z - 1));
  const __m256i ilx = _mm256_set1_epi32(l.dims.x - 1), ily = _mm256_set1_epi32(l.dims.y - 1),
                ilz = _mm256_set1_epi32(l.dims.z - 1);
  const __m256i rowStride = _mm256_set1_epi32(l.dims.x);
  const __m256i sliceStride = _mm256_set1_epi32(l.dims.x * l.dims.y);
  const __m256 lutLast = _mm256_set1_ps(static_cast<float>(l.lutSize - 1));
  const __m256i lutMaxEntry = _mm256_set1_epi32(l.lutSize - 2);
  const float* lut = &l.lut[0].r;
  const __m256 stepRatio = _mm256_set1_ps(l.stepRatio);
  const __m256 live = _mm256_cmp_ps(_mm256_add_ps(_mm256_set1_ps(static_cast<float>(x0)), lane),
                                    _mm256_set1_ps(static_cast<float>(l.rays.x)), _CMP_LT_OQ);
  __m256 acc[4] = {zero, zero, zero, zero}, carry[4] = {zero, zero, zero, zero};
  for (int s = 0; s < l.samples; ++s) {
    const __m256 pz = _mm256_set1_ps((0.5f + static_cast<float>(s)) * l.sampleStep);
    __m256i x0i, x1i, y0i, y1i, z0i, z1i;
    __m256 fx, fy, fz;
    cellAxis(px, dx, lx, ilx, x0i, x1i, fx);
    cellAxis(py, dy, ly, ily, y0i, y1i, fy);
    cellAxis(pz, dz, lz, ilz, z0i, z1i, fz);
    const __m256i r00 =
        _mm256_add_epi32(_mm256_mullo_epi32(z0i, sliceStride), _mm256_mullo_epi32(y0i, rowStride));
    const __m256i r10 =
        _mm256_add_epi32(_mm256_mullo_epi32(z0i, sliceStride), _mm256_mullo_epi32(y1i, rowStride));
    const __m256i r01 =
        _mm256_add_epi32(_mm256_mullo_epi32(z1i, sliceStride), _mm256_mullo_epi32(y0i, rowStride));
    const __m256i r11 =
        _mm256_add_epi32(_mm256_mullo_epi32(z1i, sliceStride), _mm256_mullo_epi32(y1i, rowStride));
    const __m256 c00 = cellRow(l.values, r00, x0i, x1i, fx);
    const __m256 c10 = cellRow(l.values, r10, x0i, x1i, fx);
    const __m256 c01 = cellRow(l.values, r01, x0i, x1i, fx);
    const __m256 c11 = cellRow(l.values, r11, x0i, x1i, fx);
    const __m256 c0 = _mm256_fmadd_ps(_mm256_sub_ps(c10, c00), fy, c00);
    const __m256 c1 = _mm256_fmadd_ps(_mm256_sub_ps(c11, c01), fy, c01);
    const __m256 v = _mm256_fmadd_ps(_mm256_sub_ps(c1, c0), fz, c0);
    const __m256 valid = _mm256_and_ps(_mm256_cmp_ps(v, v, _CMP_ORD_Q), live);
    const __m256 vc = _mm256_and_ps(_mm256_min_ps(_mm256_max_ps(v, zero), one), valid);
    const __m256 t = _mm256_mul_ps(vc, lutLast);
    const __m256i e = _mm256_min_epi32(_mm256_cvttps_epi32(t), lutMaxEntry);
    const __m256 w = _mm256_sub_ps(t, _mm256_cvtepi32_ps(e));
    const __m256i base = _mm256_slli_epi32(e, 2);
    __m256 tf[4];
    for (int c = 0; c < 4; ++c) {
      const __m256i idx = _mm256_add_epi32(base, _mm256_set1_epi32(c));
      const __m256 a = _mm256_i32gather_ps(lut, idx, 4);
      const __m256 b = _mm256_i32gather_ps(lut, _mm256_add_epi32(idx, _mm256_set1_epi32(4)), 4);
      tf[c] = _mm256_fmadd_ps(_mm256_sub_ps(b, a), w, a);
    }
    const __m256 take = _mm256_and_ps(valid, _mm256_cmp_ps(tf[3], zero, _CMP_GT_OQ));
    if (_mm256_movemask_ps(take) == 0) continue;
    const __m256 xa = _mm256_mul_ps(tf[3], stepRatio);
    __m256 series = _mm256_fnmadd_ps(xa, _mm256_set1_ps(1.0f / 24.0f), _mm256_set1_ps(1.0f / 6.0f));
    series = _mm256_fnmadd_ps(xa, series, half);
    series = _mm256_mul_ps(xa, _mm256_fnmadd_ps(xa, series, one));
    const __m256 small = _mm256_cmp_ps(xa, _mm256_set1_ps(1.0e-2f), _CMP_LT_OQ);
    __m256 alpha = series;
    if (_mm256_movemask_ps(small) != 0xff) {
      alpha = _mm256_blendv_ps(_mm256_sub_ps(one, expNegative(xa)), series, small);
    }
    const __m256 wgt = _mm256_mul_ps(_mm256_sub_ps(one, acc[3]), alpha);
    for (int c = 0; c < 4; ++c) {
      // Kahan-compensated as in the shader; multiplies and adds kept apart (no FMA) so the
      // rounding matches it.
      const __m256 term = c == 3 ? wgt : _mm256_mul_ps(tf[c], wgt);
      const __m256 yv = _mm256_sub_ps(term, carry[c]);
      const __m256 sum = _mm256_add_ps(acc[c], yv);
      carry[c] = _mm256_blendv_ps(carry[c], _mm256_sub_ps(_mm256_sub_ps(sum, acc[c]), yv), take);
      acc[c] = _mm256_blendv_ps(acc[c], sum, take);
    }
  }
  alignas(32) float lanes[4][8];
  for (int c = 0; c < 4; ++c) _mm256_store_ps(lanes[c], acc[c]);
  for (int k = 0; k < 8 && x0 + k < l.rays.x; ++k) {
    for (int c = 0; c < 4; ++c) out[4 * k + c] = lanes[c][k];
  }
}
#endif

}  // namespace

std::string runCpuSamplingLoop(const CpuSamplingLoop& l, std::vector<float>* out) {
#ifdef VOXFLOW_HAVE_X86
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  const bool avx2 = false;
#endif
  std::vector<float> local;
  std::vector<float>& result = out ? *out : local;
  result.assign(static_cast<std::size_t>(l.rays.x) * l.rays.y * 4, 0.0f);
  tbb::parallel_for(tbb::blocked_range<int>(0, l.rays.y), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      float* row = result.data() + static_cast<std::size_t>(y) * l.rays.x * 4;
#ifdef VOXFLOW_HAVE_X86
      if (avx2) {
        for (int x = 0; x < l.rays.x; x += 8) simdRays(l, x, y, row + 4 * x);
        continue;
      }
#endif
      for (int x = 0; x < l.rays.x; ++x) scalarRay(l, x, y, row + 4 * x);
    }
  });
  return avx2 ? "AVX2+FMA, 8 rays per instruction" : "scalar";
}

}  // namespace voxflow::detail

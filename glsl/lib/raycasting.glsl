// What every ray caster shares, matching voxflow::RaycasterBase::prepareDispatch(): entry/exit
// points, the volume (dense texture or brick pool), the transfer function, the output image, the
// sampling and compositing uniforms, and integrateSample() that classifies, shades and
// composites one sample. Include after declaring `layout(local_size...) in;`.
#include "lib/compositing.glsl"
#include "lib/transfer_function.glsl"

layout(binding = TEX_ENTRY_POINTS) uniform sampler2D entryPoints;
layout(binding = TEX_EXIT_POINTS) uniform sampler2D exitPoints;
#ifndef VOLUME_POOL
layout(binding = TEX_VOLUME) uniform sampler3D volumeData;
#endif
layout(binding = IMG_OUTPUT, OUTPUT_FORMAT) uniform writeonly image2D outputImage;  // rgba32f or rgba8

uniform vec2 valueMap;      // normalised value = texel * valueMap.x + valueMap.y
uniform double stepSize;    // dt in world units
uniform mat3 textureToWorldLinear;  // turns texture-space segments into world lengths
uniform float stepRatio;    // dt / reference length
uniform float ertThreshold;
uniform vec4 background;    // premultiplied

#ifdef VOLUME_SUBBOX
// Rendering in pieces (docs/distributed.md): the dense texture holds only the voxels
// [subBoxLo, subBoxLo + its size) of the volume's volumeDims, those the piece's samples read.
// Positions stay in the whole volume's texture space; subTexture maps them to the texture's.
uniform vec3 subBoxScale;
uniform vec3 subBoxOffset;
uniform ivec3 subBoxLo;
uniform ivec3 volumeDims;
vec3 subTexture(vec3 p) { return p * subBoxScale + subBoxOffset; }
#define VOLUME_TEXTURE_AT(p) subTexture(p)
#define VOLUME_DIMS volumeDims
#define VOXEL_OFFSET subBoxLo
#else
#define VOLUME_TEXTURE_AT(p) (p)
#define VOLUME_DIMS textureSize(volumeData, 0)
#define VOXEL_OFFSET ivec3(0)
#endif

#if defined(VOLUME_POOL)
// Through the brick pool: only resident bricks; others are transparent (NaN).
#include "lib/brick_pool.glsl"
float sampleNormalised(vec3 p) { return samplePoolNormalised(p); }
#else
#ifdef INVALID_VOXELS
float denseValue(vec2 s) { return mappedValue(s, valueMap, true); }
#else
float denseValue(vec2 s) { return mappedValue(s, valueMap, false); }
#endif
#ifdef FULL_PRECISION
// Trilinear interpolation on voxel centres with float weights from texelFetch: texture
// filtering quantises its weights to 8 bits (and llvmpipe its 8-bit results), which moves a
// sample's value by up to 1/256 of a voxel's difference - enough to miss a narrow transfer
// function. Positions clamp to the border voxels as CLAMP_TO_EDGE does.
float sampleNormalised(vec3 p) {
  ivec3 dims = VOLUME_DIMS;
#ifdef NEAREST_VOXEL
  return denseValue(texelFetch(volumeData, clamp(ivec3(floor(p * vec3(dims))), ivec3(0),
                                                 dims - 1) - VOXEL_OFFSET, 0).rg);
#else
  vec3 u = clamp(p * vec3(dims) - 0.5, vec3(0.0), vec3(dims - 1));
  ivec3 i0 = min(ivec3(floor(u)), dims - 1);
  ivec3 i1 = min(i0 + 1, dims - 1);
  vec3 f = u - vec3(i0);
  vec2 s = vec2(0.0);
  for (int c = 0; c < 8; ++c) {
    bvec3 upper = bvec3((c & 1) != 0, (c & 2) != 0, (c & 4) != 0);
    vec3 w3 = mix(1.0 - f, f, vec3(upper));
    float w = w3.x * w3.y * w3.z;
    if (w > 0.0) s += w * texelFetch(volumeData, mix(i0, i1, upper) - VOXEL_OFFSET, 0).rg;
  }
  return denseValue(s);
#endif
}
#else
float sampleNormalised(vec3 p) { return denseValue(texture(volumeData, VOLUME_TEXTURE_AT(p)).rg); }
#endif
#endif

#ifdef SHADING
#include "lib/shading.glsl"
#endif

#ifdef COLOUR_VOLUME
// A colour volume (component: colour): the colour of a sample is the volume's RGB there; the
// transfer function gives its opacity (voxflow::Volume::colour).
layout(binding = TEX_COLOUR) uniform sampler3D colourData;
vec3 volumeColour(vec3 p) { return texture(colourData, p).rgb; }
#endif

// The pixel of this invocation in the casters' 8x8 work groups. Each run of 8 consecutive
// invocations (one SIMD vector on llvmpipe) covers a 4x2 block of pixels rather than a row of 8,
// so its rays lie closer together and walk and terminate more alike (docs/performance.md).
ivec2 rayPixel() {
  uint i = gl_LocalInvocationIndex;
  uint block = i >> 3u, lane = i & 7u;
  uint blocksPerRow = gl_WorkGroupSize.x / 4u;
  uvec2 inGroup = uvec2((block % blocksPerRow) * 4u + (lane & 3u),
                        (block / blocksPerRow) * 2u + (lane >> 2u));
  return ivec2(gl_WorkGroupID.xy * gl_WorkGroupSize.xy + inGroup);
}

// The ray's segment through the volume: texture-space start and direction per world unit, its
// world length, and the offset of the first sample on the global phase (docs/conventions.md §5).
struct RaySegment {
  vec3 start;
  vec3 dirTex;
  float len;
  float dt;
  float s0;
  int samples;  // sample j lies at start + (s0 + j * dt) * dirTex, j < samples
  vec3 toEye;   // world space, back along the ray: the headlight of every kind of view
  // Rendering in pieces (VOLUME_PIECE): this rank's samples are [first, samples); `samples` is
  // the ray's count otherwise, and `first` 0. Pre-integrated, the stretch from the last sample
  // to the exit is integrated where ownsExit.
  int first;
  bool ownsExit;
};

vec3 samplePosition(RaySegment seg, int j) {
  return seg.start + (seg.s0 + float(j) * seg.dt) * seg.dirTex;
}

#ifdef VOLUME_PIECE
// Sort-last rendering over ranks (docs/distributed.md): this rank renders the samples whose
// positions lie in its piece, lo <= p < hi (faces on the volume's boundary are open). Every rank
// computes the same positions, so each sample has exactly one owner, whatever the rounding.
uniform vec3 pieceLo;
uniform vec3 pieceHi;
bool inPiece(vec3 p) { return all(greaterThanEqual(p, pieceLo)) && all(lessThan(p, pieceHi)); }
// Whether sample j has crossed every face through which the ray enters the piece: false, then
// true along the ray, since each coordinate of a sample is monotone in j.
bool enteredPiece(RaySegment seg, int j) {
  vec3 p = samplePosition(seg, j);
  bvec3 up = greaterThan(seg.dirTex, vec3(0.0)), down = lessThan(seg.dirTex, vec3(0.0));
  bvec3 aboveLo = greaterThanEqual(p, pieceLo), belowHi = lessThan(p, pieceHi);
  bvec3 still = bvec3(!up.x && !down.x, !up.y && !down.y, !up.z && !down.z);
  return all(bvec3((up.x && aboveLo.x) || (down.x && belowHi.x) ||
                       (still.x && aboveLo.x && belowHi.x),
                   (up.y && aboveLo.y) || (down.y && belowHi.y) ||
                       (still.y && aboveLo.y && belowHi.y),
                   (up.z && aboveLo.z) || (down.z && belowHi.z) ||
                       (still.z && aboveLo.z && belowHi.z)));
}
// Whether sample j has not yet crossed a face through which the ray leaves the piece: true, then
// false along the ray.
bool beforePieceExit(RaySegment seg, int j) {
  vec3 p = samplePosition(seg, j);
  bvec3 up = greaterThan(seg.dirTex, vec3(0.0)), down = lessThan(seg.dirTex, vec3(0.0));
  bvec3 aboveLo = greaterThanEqual(p, pieceLo), belowHi = lessThan(p, pieceHi);
  return all(bvec3(!(up.x && !belowHi.x) && !(down.x && !aboveLo.x),
                   !(up.y && !belowHi.y) && !(down.y && !aboveLo.y),
                   !(up.z && !belowHi.z) && !(down.z && !aboveLo.z)));
}
// The samples of the piece are one run of indices; both ends by bisection (exact, at most
// 2 log2(samples) tests).
void restrictToPiece(inout RaySegment seg) {
  int n = seg.samples;
  int lo = 0, hi = n;
  while (lo < hi) {
    int mid = (lo + hi) >> 1;
    if (enteredPiece(seg, mid)) hi = mid; else lo = mid + 1;
  }
  int first = lo;
  hi = n;
  while (lo < hi) {
    int mid = (lo + hi) >> 1;
    if (beforePieceExit(seg, mid)) lo = mid + 1; else hi = mid;
  }
  seg.first = first;
  seg.samples = lo;
  // The stretch to the exit goes with the last sample (with none, with the entry point).
  seg.ownsExit = n > 0 ? (first < lo && lo == n) : inPiece(seg.start);
}
#endif

// False where the pixel's ray misses the volume.
bool raySegment(ivec2 px, out RaySegment seg) {
  vec4 entry = texelFetch(entryPoints, px, 0);
  vec4 exit = texelFetch(exitPoints, px, 0);
  // The segment's world length comes from its texture-space end points, not from exit.w -
  // entry.w, which loses all precision for far cameras.
  vec3 segment = exit.xyz - entry.xyz;
  seg.len = length(textureToWorldLinear * segment);
  if (!(entry.w >= 0.0 && seg.len > 0.0)) return false;
  seg.start = entry.xyz;
  seg.dirTex = segment / seg.len;
  seg.dt = float(stepSize);
  seg.s0 = firstSampleOffset(entry.w, stepSize);
  seg.samples = sampleCount(seg.s0, seg.len, seg.dt);
  seg.toEye = -normalize(textureToWorldLinear * seg.dirTex);
  seg.first = 0;
  seg.ownsExit = true;
#ifdef VOLUME_PIECE
  restrictToPiece(seg);
#endif
  return true;
}

// What a ray carries: the premultiplied colour and opacity so far with their Kahan carry
// (COMPENSATED), and, pre-integrated, the last sample's index and value (the front of the next
// segment).
struct RayState {
  vec4 acc;
  vec4 carry;
  int lastIndex;
  float lastValue;
};

RayState startRay() { return RayState(vec4(0.0), vec4(0.0), -2147483647, 0.0); }

// Front to back, premultiplied. With COMPENSATED (RaycasterBase::prepareDispatch: rays that may
// take more than kPlainCompositingSamples samples) the sum keeps a Kahan carry, since a long ray
// of faint samples adds increments far below the sum's last bit. Shorter rays sum plainly: n
// float additions of terms at most 1 are off by at most about 2n 2^-24 (docs/accuracy.md).
void composite(inout RayState st, vec3 color, float alpha) {
  float w = (1.0 - st.acc.a) * alpha;
#ifdef COMPENSATED
  precise vec4 y = vec4(w * color, w) - st.carry;
  precise vec4 t = st.acc + y;
  st.carry = (t - st.acc) - y;
  st.acc = t;
#else
  st.acc += vec4(w * color, w);
#endif
}

#ifdef PREINTEGRATED
// The transfer function's prefix integrals at prefixSize values i / (prefixSize - 1), in double
// (voxflow::TransferFunction::prefixIntegrals): entry 2i holds (integral of colour * tau,
// integral of tau) over [0, i / (prefixSize - 1)], entry 2i + 1 (integral of the colour over
// opaque stretches, their length). Between values they are interpolated linearly (tau constant
// over an entry), so any segment's integral is a difference of two interpolated prefixes: no
// N x N table whose bilinear lookup would smear features one or two entries wide, and no limit
// on how narrow a segment or a feature may be (docs/accuracy.md).
layout(std430, binding = SSBO_TF_PREFIX) readonly buffer TransferFunctionPrefix {
  dvec4 tfPrefix[];
};
uniform int prefixSize;

// The classification of [lo, hi] inside [0, 1] (lo <= hi).
vec4 insideSegment(float loF, float hiF) {
  double last = double(prefixSize - 1);
  double x0 = double(loF) * last, x1 = double(hiF) * last;
  int i0 = min(int(x0), prefixSize - 2), i1 = min(int(x1), prefixSize - 2);
  double w0 = x0 - double(i0), w1 = x1 - double(i1);
  dvec4 d0 = mix(tfPrefix[2 * i0], tfPrefix[2 * i0 + 2], w0);
  dvec4 d1 = mix(tfPrefix[2 * i1], tfPrefix[2 * i1 + 2], w1);
  dvec4 depth = d1 - d0;
  double len = (x1 - x0) / last;
  bool point = !(x1 - x0 > 1.0e-6);
  if (point) depth = (tfPrefix[2 * i0 + 2] - tfPrefix[2 * i0]) * last;  // tau of the entry
#ifdef TF_OPAQUE
  dvec4 o0 = mix(tfPrefix[2 * i0 + 1], tfPrefix[2 * i0 + 3], w0);
  dvec4 o1 = mix(tfPrefix[2 * i1 + 1], tfPrefix[2 * i1 + 3], w1);
  dvec4 opaque = point ? tfPrefix[2 * i0 + 3] - tfPrefix[2 * i0 + 1] : o1 - o0;
  double opaqueShare = point ? opaque.w * last : opaque.w / len;
  if (opaqueShare > 1.0e-9) return vec4(vec3(opaque.xyz / opaque.w), 1.0e30);
#endif
  double mean = point ? depth.w : depth.w / len;
  vec3 color = depth.w > 0.0 ? vec3(clamp(depth.xyz / depth.w, 0.0, 1.0)) : vec3(0.0);
  return vec4(color, float(max(mean, 0.0)));
}

// The segment from value `front` to `back`: the prefix integrals over the part inside [0, 1],
// the end entries' constant classification (uniforms: no fetch) over what lies beyond (the
// transfer function is constant there), combined by optical depth.
uniform vec4 tfBelow;  // classify(0)
uniform vec4 tfAbove;  // classify(1)
vec4 classifySegment(float front, float back) {
  float lo = min(front, back), hi = max(front, back);
  vec4 mid = insideSegment(clamp(lo, 0.0, 1.0), clamp(hi, 0.0, 1.0));
  // The shares of the segment below, inside and above [0, 1] (all inside when front == back).
  float len = max(hi - lo, 1.0e-30);
  float below = clamp((min(hi, 0.0) - lo) / len, 0.0, 1.0);
  float above = clamp((hi - max(lo, 1.0)) / len, 0.0, 1.0);
  float inside = max(1.0 - below - above, 0.0);
  float depth = below * tfBelow.a + inside * mid.a + above * tfAbove.a;
  vec3 color = (below * tfBelow.a * tfBelow.rgb + inside * mid.a * mid.rgb +
                above * tfAbove.a * tfAbove.rgb) / max(depth, 1.0e-30);
  return vec4(depth > 0.0 ? color : mid.rgb, depth);
}
#endif

// Classifies, shades (with the gradient at `shadeAt`) and composites the stretch with values
// `front` -> `v`, of `fraction` of a step; true once the ray is opaque enough to stop (early ray
// termination).
bool integrateStretch(inout RayState st, RaySegment seg, vec3 shadeAt, float front, float v,
                      float fraction) {
  if (isNaNBits(v)) return false;  // NaN voxels are transparent
#ifdef PREINTEGRATED
  vec4 tf = classifySegment(isNaNBits(front) ? v : front, v);
#else
#ifdef VALUE_BINS
  if (!mayContribute(v)) return false;
#endif
  vec4 tf = classify(v);
#endif
  if (tf.a <= 0.0) return false;
  float alpha = sampleAlpha(tf.a, stepRatio * fraction);
  vec3 color = tf.rgb;
#ifdef COLOUR_VOLUME
  color = volumeColour(shadeAt);
#endif
#ifdef SHADING
  color = shade(color, gradientAt(shadeAt), seg.toEye);
#endif
  composite(st, color, alpha);
  return st.acc.a >= ertThreshold;
}

#ifdef ADAPTIVE_REFINEMENT
uniform int maxSubsteps;        // the most chords one cell piece is split into
uniform float refineTolerance;  // normalised value: half a pre-integration table entry
uniform ivec3 volumeDims;       // voxels: cell faces are the planes through voxel centres

// Trilinear interpolation is cubic along a ray inside a cell and only continuous across cell
// faces, so a step through steep data can cross a narrow transfer-function feature and come
// back without either sample seeing it. Refined, the stretch is cut where it crosses cell faces
// (walked as a DDA); inside each piece the value is one cell's cubic, whose second derivative is
// linear: the values at 0, 1/3, 2/3 and 1 of the piece give its largest curvature M exactly,
// and 3m chords (m >= 1) with M / (8 (3m)^2) <= tolerance follow the cubic to within the
// tolerance (the 1/3 and 2/3 values are chord ends). A piece whose curvature needs no chord
// besides its ends, or whose whole range (the four values widened by M / 72, the furthest a
// cubic of curvature M strays from those chords) is invisible, is one chord. Each chord is
// pre-integrated; the stretch is shaded once, at its middle. True once the ray is opaque enough
// to stop.
bool refinedSpan(inout RayState st, RaySegment seg, vec3 frontAt, vec3 backAt, float front,
                 float back, float fraction) {
  vec3 dims = vec3(volumeDims);
  vec3 ua = frontAt * dims - 0.5;
  vec3 du = backAt * dims - 0.5 - ua;
  // Parameter of the next face crossing per axis, and the parameter between crossings.
  // No loop over the axes: drivers with a loop limit (llvmpipe) count every iteration.
  bvec3 up = greaterThan(du, vec3(0.0)), moving = notEqual(du, vec3(0.0));
  vec3 face = mix(ceil(ua) - 1.0, floor(ua) + 1.0, vec3(up));
  vec3 safeDu = mix(vec3(1.0), du, vec3(moving));
  vec3 next = mix(vec3(2.0), (face - ua) / safeDu, vec3(moving));
  vec3 delta = mix(vec3(2.0), 1.0 / abs(safeDu), vec3(moving));
#ifdef SHADING
  bool haveGradient = false;
  vec3 gradient = vec3(0.0);
#endif
  float prev = front;
  float sFrom = 0.0;
  for (int piece = 0; piece < 8 && sFrom < 1.0; ++piece) {
    float sTo = piece == 7 ? 1.0 : min(min(min(next.x, next.y), next.z), 1.0);
    next += delta * vec3(lessThanEqual(next, vec3(sTo)));
    float v0 = prev;
    float v1 = sampleNormalised(mix(frontAt, backAt, mix(sFrom, sTo, 1.0 / 3.0)));
    float v2 = sampleNormalised(mix(frontAt, backAt, mix(sFrom, sTo, 2.0 / 3.0)));
    float v3 = sTo >= 1.0 ? back : sampleNormalised(mix(frontAt, backAt, sTo));
    int m = 0;  // 3m chords; 0: one chord
    float c1 = 9.0 * (v0 - 2.0 * v1 + v2), c2 = 9.0 * (v1 - 2.0 * v2 + v3);
    float curvature = max(abs(2.0 * c1 - c2), abs(2.0 * c2 - c1));
    if (curvature > 8.0 * refineTolerance) {  // one chord is off by more than the tolerance
      float lowest = min(min(v0, v1), min(v2, v3)) - curvature / 72.0;
      float highest = max(max(v0, v1), max(v2, v3)) + curvature / 72.0;
      if (classifySegment(lowest, highest).a > 0.0) {
        m = clamp(int(ceil(sqrt(curvature / (8.0 * refineTolerance)) / 3.0)), 1,
                  max(maxSubsteps / 3, 1));
      }
    }
    int k = m == 0 ? 1 : 3 * m;
    float share = fraction * (sTo - sFrom) / float(k);
    for (int j = 1; j <= k; ++j) {
      float v;
      if (j == k) {
        v = v3;
      } else if (j == m) {
        v = v1;
      } else if (j == 2 * m) {
        v = v2;
      } else {
        v = sampleNormalised(mix(frontAt, backAt, mix(sFrom, sTo, float(j) / float(k))));
      }
      float from = isNaNBits(prev) ? v : prev;
      prev = v;
      if (isNaNBits(v)) continue;  // NaN voxels are transparent
      vec4 tf = classifySegment(from, v);
      if (tf.a <= 0.0) continue;
      vec3 color = tf.rgb;
#ifdef COLOUR_VOLUME
      color = volumeColour(0.5 * (frontAt + backAt));
#endif
#ifdef SHADING
      if (!haveGradient) {
        gradient = gradientAt(0.5 * (frontAt + backAt));
        haveGradient = true;
      }
      color = shade(color, gradient, seg.toEye);
#endif
      composite(st, color, sampleAlpha(tf.a, stepRatio * share));
      if (st.acc.a >= ertThreshold) return true;
    }
    sFrom = sTo;
  }
  return false;
}
#endif

#ifdef PREINTEGRATED
// The stretch from `frontAt` (value `front`) to `backAt` (value `back`), `fraction` of a step:
// pre-integrated with the value linear in between, or, refined, following the trilinear field.
bool integrateSpan(inout RayState st, RaySegment seg, vec3 frontAt, vec3 backAt, float front,
                   float back, float fraction) {
#ifdef ADAPTIVE_REFINEMENT
  if (!isNaNBits(front) && !isNaNBits(back)) {
    return refinedSpan(st, seg, frontAt, backAt, front, back, fraction);
  }
#endif
  return integrateStretch(st, seg, 0.5 * (frontAt + backAt), front, back, fraction);
}
#endif

// Sample j of the segment. Pre-integrated, it stands for the stretch from sample j - 1 to j
// (sample 0: from the entry point, a fraction s0 / dt of a step), shaded at the stretch's middle
// as the reference does (second order): the front value is the last sample's when that was
// j - 1, else it is fetched (after skipped space); a NaN front takes the back's value.
bool integrateSample(inout RayState st, RaySegment seg, int j) {
  vec3 p = samplePosition(seg, j);
  float v = sampleNormalised(p);
#ifdef PREINTEGRATED
  // Ifs, not ?: - a select would fetch the front for every sample on SIMD drivers.
  float front = st.lastValue;
  float fraction = 1.0;
  vec3 frontAt = j == 0 ? seg.start : samplePosition(seg, j - 1);
  if (j == 0) {
    front = sampleNormalised(seg.start);
    fraction = seg.s0 / seg.dt;
  } else if (st.lastIndex != j - 1) {
    front = sampleNormalised(frontAt);
  }
  st.lastIndex = j;
  st.lastValue = v;
  return integrateSpan(st, seg, frontAt, p, front, v, fraction);
#else
  return integrateStretch(st, seg, p, 0.0, v, 1.0);
#endif
}

#ifdef PREINTEGRATED
// Pre-integrated, the ESS casters traverse to the exit (the last stretch may need integrating).
const bool kToTheExit = true;
// Where the last sample lies along the segment (before the entry when there is none).
float lastSampleOffset(RaySegment seg) {
  return seg.samples > 0 ? seg.s0 + float(seg.samples - 1) * seg.dt : -1.0;
}
// The stretch from the last sample (the entry point when there is none) to the exit point, so
// that pre-integration covers the whole [entry, exit] as the reference does. A ray caster calls
// it once per ray, after its samples, unless the ray terminated early.
bool integrateExit(inout RayState st, RaySegment seg) {
  int n = seg.samples;
  vec3 p = seg.start + seg.len * seg.dirTex;
  float v = sampleNormalised(p);
  float front;
  float fraction;
  vec3 frontAt = n == 0 ? seg.start : samplePosition(seg, n - 1);
  if (n == 0) {
    front = sampleNormalised(seg.start);
    fraction = seg.len / seg.dt;
  } else {
    front = st.lastValue;
    if (st.lastIndex != n - 1) front = sampleNormalised(frontAt);
    fraction = max(seg.len - lastSampleOffset(seg), 0.0) / seg.dt;
  }
  st.lastIndex = n;
  st.lastValue = v;
  return integrateSpan(st, seg, frontAt, p, front, v, fraction);
}
#else
const bool kToTheExit = false;
#endif

// Sample windows, for the empty-space-skipping casters: their walk gathers the sample indices to
// take into a window of 32 consecutive indices (a bit each), then the ray takes them, and so on
// in turns. On SIMD drivers (llvmpipe's 8 lanes) every lane then samples at once; walking and
// sampling node by node left most lanes idle in each node's sample loop while their neighbours
// walked (docs/performance.md).
// Adds the sample indices [from, to) to the window of 32 that starts at index w; what lies
// beyond the window is left pending for the next window.
void addStretch(int from, int to, int w, inout uint mask, inout int pendingFrom,
                inout int pendingTo, inout bool full) {
  int end = min(to, w + 32);
  if (from < end) {
    int n = end - from;
    mask |= (n >= 32 ? 0xffffffffu : ((1u << uint(n)) - 1u)) << uint(from - w);
  }
  if (to > w + 32) {
    pendingFrom = max(from, w + 32);
    pendingTo = to;
    full = true;
  } else {
    pendingFrom = 0;
    pendingTo = 0;
  }
}

// Takes the window's samples, in order; true once the ray terminated.
#ifdef VISIBLE_WINDOWS
// VISIBLE_WINDOWS (point samples, with VALUE_BINS; set by RaycasterBase where the driver's
// loop limit leaves room). A branch costs a whole SIMD vector on llvmpipe whenever one of its
// lanes takes it, so a sample's `if (transparent) return` saved little: one lane's visible
// sample made all eight pay for its lookup, gradient and shading. So the window is taken in two
// passes (docs/performance.md): each sample is fetched and its value bin tested, then only the
// visible ones, in order, are classified, shaded and composited, every lane at once. The values
// wait in an array: fetching them again cost 15% on data that is mostly visible.
// Samples w + b for the set bits b of `mask` in order; true once the ray is opaque enough to
// stop. `samplesTaken` counts the window's samples up to the last one integrated.
bool takeWindow(inout RayState st, RaySegment seg, int w, uint mask, inout int samplesTaken) {
  float values[32];
  uint visible = 0u;
  uint rest = mask;
  while (rest != 0u) {
    int b = findLSB(rest);
    rest &= rest - 1u;
    float v = sampleNormalised(samplePosition(seg, w + b));
    values[b] = v;
    if (!isNaNBits(v) && mayContribute(v)) visible |= 1u << uint(b);
  }
  bool done = false;
  int last = 31;
  while (visible != 0u && !done) {
    int b = findLSB(visible);
    visible &= visible - 1u;
    done = integrateStretch(st, seg, samplePosition(seg, w + b), 0.0, values[b], 1.0);
    last = b;
  }
  uint upTo = done && last < 31 ? (2u << uint(last)) - 1u : 0xffffffffu;
  samplesTaken += bitCount(mask & upTo);
  return done;
}
#else
bool takeWindow(inout RayState st, RaySegment seg, int w, uint mask, inout int samplesTaken) {
  bool done = false;
  while (mask != 0u && !done) {
    int b = findLSB(mask);
    mask &= mask - 1u;
    ++samplesTaken;
    done = integrateSample(st, seg, w + b);
  }
  return done;
}
#endif

// Samples [from, to) in windows of 32 (takeWindow); true once the ray is opaque enough to stop.
bool takeRun(inout RayState st, RaySegment seg, int from, int to, inout int samplesTaken) {
  bool done = false;
  for (int w = from; w < to && !done; w += 32) {
    int n = min(to - w, 32);
    done = takeWindow(st, seg, w, n == 32 ? 0xffffffffu : (1u << uint(n)) - 1u, samplesTaken);
  }
  return done;
}

// Background behind the ray, then the pixel.
void storePixel(ivec2 px, vec4 acc) {
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

// What every ray caster shares, matching voxflow::RaycasterBase::prepareDispatch(): entry/exit
// points, the volume (dense texture or brick pool), the transfer function, the output image, the
// sampling and compositing uniforms, and integrateSample() that classifies, shades and
// composites one sample. Include after declaring `layout(local_size...) in;`.
#include "lib/compositing.glsl"
#include "lib/transfer_function.glsl"

layout(binding = 0) uniform sampler2D entryPoints;
layout(binding = 1) uniform sampler2D exitPoints;
#ifndef VOLUME_POOL
layout(binding = 2) uniform sampler3D volumeData;
#endif
layout(binding = 0, OUTPUT_FORMAT) uniform writeonly image2D outputImage;  // rgba32f or rgba8

uniform vec2 valueMap;      // normalised value = texel * valueMap.x + valueMap.y
uniform double stepSize;    // dt in world units
uniform mat3 textureToWorldLinear;  // turns texture-space segments into world lengths
uniform float stepRatio;    // dt / reference length
uniform float ertThreshold;
uniform vec4 background;    // premultiplied

#if defined(VOLUME_POOL)
// Through the brick pool: only resident bricks; others are transparent (NaN).
#include "lib/brick_pool.glsl"
float sampleNormalised(vec3 p) { return samplePoolNormalised(p); }
#elif defined(INVALID_VOXELS)
// R: value (0 where invalid), G: validity. A sample leaning on invalid voxels by more than half
// an 8-bit filtering weight is NaN (skipped); a lighter touch is renormalised over the valid ones
// (the reference renderer does the same).
float sampleNormalised(vec3 p) {
  vec2 s = texture(volumeData, p).rg;
  if (s.g < 1.0 - 1.0 / 512.0) return uintBitsToFloat(0x7fc00000u);
  return (s.r / s.g) * valueMap.x + valueMap.y;
}
#else
float sampleNormalised(vec3 p) { return texture(volumeData, p).r * valueMap.x + valueMap.y; }
#endif

#ifdef SHADING
#include "lib/shading.glsl"
#endif

// The ray's segment through the volume: texture-space start and direction per world unit, its
// world length, and the offset of the first sample on the global phase (DESIGN §5).
struct RaySegment {
  vec3 start;
  vec3 dirTex;
  float len;
  float dt;
  float s0;
  int samples;  // sample j lies at start + (s0 + j * dt) * dirTex, j < samples
  vec3 toEye;   // world space, back along the ray: the headlight of every kind of view
};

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
  return true;
}

vec3 samplePosition(RaySegment seg, int j) {
  return seg.start + (seg.s0 + float(j) * seg.dt) * seg.dirTex;
}

// Classifies, shades and composites the sample at p into acc; true once the ray is opaque
// enough to stop (early ray termination).
bool integrateSample(inout vec4 acc, vec3 p, vec3 toEye) {
  float v = sampleNormalised(p);
  if (isNaNBits(v)) return false;  // NaN voxels are transparent
  vec4 tf = classify(v);
  if (tf.a <= 0.0) return false;
  float alpha = sampleAlpha(tf.a, stepRatio);
  vec3 color = tf.rgb;
#ifdef SHADING
  color = shade(color, gradientAt(p), toEye);
#endif
  compositeFrontToBack(acc, color, alpha);
  return acc.a >= ertThreshold;
}

// Background behind the ray, then the pixel.
void storePixel(ivec2 px, vec4 acc) {
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

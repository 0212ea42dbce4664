#version 450 core
// Brute-force ray caster (DESIGN §5): global sample phase, exact opacity correction,
// front-to-back premultiplied compositing, early ray termination; shading only with SHADING.
layout(local_size_x = 8, local_size_y = 8) in;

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
uniform mat4 textureToWorld;
uniform vec3 eyePosition;
uniform int orthographic;
uniform vec3 viewForward;
#endif

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 size = imageSize(outputImage);
  if (any(greaterThanEqual(px, size))) return;
  vec4 entry = texelFetch(entryPoints, px, 0);
  vec4 exit = texelFetch(exitPoints, px, 0);
  vec4 acc = vec4(0.0);
  // The segment's world length comes from its texture-space end points, not from exit.w -
  // entry.w, which loses all precision for far cameras.
  vec3 segment = exit.xyz - entry.xyz;
  float len = length(textureToWorldLinear * segment);
  if (entry.w >= 0.0 && len > 0.0) {
    vec3 dirTex = segment / len;
    float dt = float(stepSize);
    float s0 = firstSampleOffset(entry.w, stepSize);
    int n = sampleCount(s0, len, dt);
    for (int j = 0; j < n; ++j) {
      vec3 p = entry.xyz + (s0 + float(j) * dt) * dirTex;
      float v = sampleNormalised(p);
      if (isNaNBits(v)) continue;  // NaN voxels are transparent
      vec4 tf = classify(v);
      if (tf.a <= 0.0) continue;
      float alpha = sampleAlpha(tf.a, stepRatio);
      vec3 color = tf.rgb;
#ifdef SHADING
      vec3 pw = (textureToWorld * vec4(p, 1.0)).xyz;
      vec3 toEye = orthographic == 1 ? -viewForward : normalize(eyePosition - pw);
      color = shade(color, gradientAt(p), toEye);
#endif
      compositeFrontToBack(acc, color, alpha);
      if (acc.a >= ertThreshold) break;
    }
  }
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

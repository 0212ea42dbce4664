#version 450 core
// Entry and exit points of the volume's box along each camera ray, as texture-space positions
// (xyz) and the ray distance t (w); a miss has w = -1. Computed analytically per pixel, so the
// camera-inside case needs no capping geometry: entry is then on the near plane.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/camera_ray.glsl"

layout(binding = 0, rgba32f) uniform writeonly image2D entryImage;
layout(binding = 1, rgba32f) uniform writeonly image2D exitImage;
uniform mat4 worldToTexture;

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 size = imageSize(entryImage);
  if (any(greaterThanEqual(px, size))) return;
  vec2 ndc = (vec2(px) + 0.5) / vec2(size) * 2.0 - 1.0;
  CameraRay ray = cameraRay(ndc);
  // An affine map keeps the ray parameter, so t stays a world-space distance.
  vec3 o = (worldToTexture * vec4(ray.origin, 1.0)).xyz;
  vec3 d = (worldToTexture * vec4(ray.direction, 0.0)).xyz;
  float tEnter = ray.tNear;
  float tExit = ray.tFar;
  for (int i = 0; i < 3; ++i) {
    if (abs(d[i]) < 1e-20) {
      if (o[i] < 0.0 || o[i] > 1.0) tExit = -1.0;  // parallel to and outside this slab
    } else {
      float t0 = (0.0 - o[i]) / d[i];
      float t1 = (1.0 - o[i]) / d[i];
      tEnter = max(tEnter, min(t0, t1));
      tExit = min(tExit, max(t0, t1));
    }
  }
  if (tExit > tEnter && tExit > 0.0) {
    imageStore(entryImage, px, vec4(clamp(o + tEnter * d, 0.0, 1.0), tEnter));
    imageStore(exitImage, px, vec4(clamp(o + tExit * d, 0.0, 1.0), tExit));
  } else {
    imageStore(entryImage, px, vec4(0.0, 0.0, 0.0, -1.0));
    imageStore(exitImage, px, vec4(0.0, 0.0, 0.0, -1.0));
  }
}

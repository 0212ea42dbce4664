#version 450 core
// Entry and exit points of the volume's box along each camera ray, as texture-space positions
// (xyz) and the ray distance t (w); a miss has w = -1. Computed analytically per pixel, in
// double precision, so the camera-inside case needs no capping geometry (entry is then on the
// near plane) and far cameras keep exact positions. With MULTI_VIEW the image is a quilt of
// tiles, one per light-field view, all computed in this one dispatch.
layout(local_size_x = 8, local_size_y = 8) in;

#include "lib/camera_ray.glsl"

layout(binding = IMG_ENTRY_POINTS, rgba32f) uniform writeonly image2D entryImage;
layout(binding = IMG_EXIT_POINTS, rgba32f) uniform writeonly image2D exitImage;
uniform dmat4 worldToTexture;

#ifdef GEOMETRY_DEPTH
// Window depth [0,1] of opaque geometry drawn with this camera's projection (a host's depth
// buffer, e.g. VTK's): rays end where they reach it, so geometry inside the volume hides what
// lies behind it. 1 is the far plane: nothing there.
layout(binding = TEX_GEOMETRY_DEPTH) uniform sampler2D geometryDepth;
#endif

#ifdef MULTI_VIEW
// Per view, five dvec4: eye (xyz) and near, forward and far, right, up, half extent and shift
// (voxflow::MultiViewEntryExitPoints).
layout(std430, binding = SSBO_VIEW_CAMERAS) readonly buffer ViewCameras { dvec4 viewCameras[]; };
uniform ivec2 tiles;
uniform ivec2 tileSize;
#endif

#ifdef VIEW_SUBSET
// A view-parallel run (docs/distributed.md): this rank's rays are those of views v with
// v % viewRanks == viewRank; the others miss, so no ray caster samples them here.
uniform int viewRank;
uniform int viewRanks;
#endif

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 size = imageSize(entryImage);
  if (any(greaterThanEqual(px, size))) return;
#ifdef MULTI_VIEW
  ivec2 tile = px / tileSize;
  int v = tile.y * tiles.x + tile.x;
#else
  int v = 0;
#endif
#ifdef VIEW_SUBSET
  if (v % viewRanks != viewRank) {
    imageStore(entryImage, px, vec4(0.0, 0.0, 0.0, -1.0));
    imageStore(exitImage, px, vec4(0.0, 0.0, 0.0, -1.0));
    return;
  }
#endif
#ifdef MULTI_VIEW
  dvec2 ndc = (dvec2(px - tile * tileSize) + 0.5) / dvec2(tileSize) * 2.0 - 1.0;
  dvec4 eye = viewCameras[5 * v], fwd = viewCameras[5 * v + 1];
  dvec4 right = viewCameras[5 * v + 2], up = viewCameras[5 * v + 3];
  dvec4 lens = viewCameras[5 * v + 4];
  CameraRay ray = perspectiveRay(eye.xyz, fwd.xyz, right.xyz, up.xyz, lens.xy, lens.zw, eye.w,
                                 fwd.w, ndc);
#else
  dvec2 ndc = (dvec2(px) + 0.5) / dvec2(size) * 2.0 - 1.0;
  CameraRay ray = cameraRay(ndc);
#endif
  // An affine map keeps the ray parameter, so t stays a world-space distance.
  dvec3 o = (worldToTexture * dvec4(ray.origin, 1.0)).xyz;
  dvec3 d = (worldToTexture * dvec4(ray.direction, 0.0)).xyz;
  double tEnter = ray.tNear;
  double tExit = ray.tFar;
#ifdef GEOMETRY_DEPTH
  double depth = double(texelFetch(geometryDepth, px, 0).r);
  if (depth < 1.0) {
    // Eye-space distance along the view direction of the depth buffer's value (the standard GL
    // projections), then the distance along this ray from its origin.
    double zn = 2.0 * depth - 1.0;
    if (cameraOrthographic == 1) {
      tExit = min(tExit, 0.5 * (zn + 1.0) * (cameraFar - cameraNear));
    } else {
      double zEye = 2.0 * cameraNear * cameraFar /
                    ((cameraFar + cameraNear) - zn * (cameraFar - cameraNear));
      tExit = min(tExit, zEye / dot(ray.direction, cameraForward));
    }
  }
#endif
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      // Parallel to this slab: inside it (boundary included) or missing the box entirely.
      if (o[i] < 0.0 || o[i] > 1.0) tExit = -1.0;
    } else {
      double t0 = (0.0 - o[i]) / d[i];
      double t1 = (1.0 - o[i]) / d[i];
      tEnter = max(tEnter, min(t0, t1));
      tExit = min(tExit, max(t0, t1));
    }
  }
  if (tExit > tEnter && tExit > 0.0) {
    imageStore(entryImage, px, vec4(vec3(clamp(o + tEnter * d, 0.0, 1.0)), float(tEnter)));
    imageStore(exitImage, px, vec4(vec3(clamp(o + tExit * d, 0.0, 1.0)), float(tExit)));
  } else {
    imageStore(entryImage, px, vec4(0.0, 0.0, 0.0, -1.0));
    imageStore(exitImage, px, vec4(0.0, 0.0, 0.0, -1.0));
  }
}

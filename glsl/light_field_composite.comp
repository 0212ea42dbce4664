#version 450 core
// Final compositing of the brick-based light-field ray caster (thesis §5.3 step 6): per quilt
// pixel, its view's sub-buffers front to back, then the background. As in the thesis, each
// work group (an 8x8 screen tile) first lists the sub-buffers that touch it, in order, so its
// pixels do not each test every sub-buffer of the view.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = IMG_OUTPUT, OUTPUT_FORMAT) uniform writeonly image2D outputImage;
// Per sub-buffer, two ivec4: (lo x, lo y, width, height), (offset, -, -, -).
layout(std430, binding = SSBO_LF_SUB_BUFFER_TABLE) readonly buffer SubBufferTable { ivec4 subBuffers[]; };
layout(std430, binding = SSBO_LF_SUB_BUFFERS) readonly buffer SubBuffers { vec4 subBufferPixels[]; };
// Per view: its first sub-buffer and their count.
layout(std430, binding = SSBO_LF_VIEW_RANGES) readonly buffer ViewRanges { ivec2 viewRanges[]; };
uniform ivec2 tiles;
uniform ivec2 tileSize;
uniform vec4 background;  // premultiplied

const int kListCapacity = 1024;
shared int tileList[kListCapacity];
shared int tileListLength;  // -1: the tile is not within one view, or the list overflowed

int viewOf(ivec2 px) {
  ivec2 t = px / tileSize;
  return t.y * tiles.x + t.x;
}

void composite(inout vec4 acc, int k, ivec2 local) {
  ivec4 r = subBuffers[2 * k];
  ivec2 q = local - r.xy;
  if (q.x < 0 || q.y < 0 || q.x >= r.z || q.y >= r.w) return;
  acc += (1.0 - acc.a) * subBufferPixels[subBuffers[2 * k + 1].x + q.y * r.z + q.x];
}

void main() {
  ivec2 size = imageSize(outputImage);
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 groupLo = ivec2(gl_WorkGroupID.xy) * 8;
  ivec2 groupHi = min(groupLo + 7, size - 1);
  int view = viewOf(groupLo);
  ivec2 range = viewRanges[view];
  if (gl_LocalInvocationIndex == 0u) {
    int n = -1;
    if (viewOf(groupHi) == view) {
      // The group's pixels in view-tile coordinates: [lo, hi].
      ivec2 origin = (groupLo / tileSize) * tileSize;
      ivec2 lo = groupLo - origin, hi = groupHi - origin;
      n = 0;
      for (int k = range.x; k < range.x + range.y; ++k) {
        ivec4 r = subBuffers[2 * k];
        if (r.x > hi.x || r.y > hi.y || r.x + r.z <= lo.x || r.y + r.w <= lo.y) continue;
        if (n == kListCapacity) {
          n = -1;
          break;
        }
        tileList[n++] = k;
      }
    }
    tileListLength = n;
  }
  barrier();
  if (any(greaterThanEqual(px, size))) return;
  int v = viewOf(px);
  ivec2 local = px - (px / tileSize) * tileSize;
  vec4 acc = vec4(0.0);
  int n = tileListLength;
  if (n >= 0) {
    for (int i = 0; i < n; ++i) composite(acc, tileList[i], local);
  } else {
    ivec2 own = viewRanges[v];
    for (int k = own.x; k < own.x + own.y; ++k) composite(acc, k, local);
  }
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

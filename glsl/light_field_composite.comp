#version 450 core
// Final compositing of the brick-based light-field ray caster (thesis §5.3 step 6): per quilt
// pixel, its view's sub-buffers front to back, then the background.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = 0, OUTPUT_FORMAT) uniform writeonly image2D outputImage;
// Per sub-buffer, two ivec4: (lo x, lo y, width, height), (offset, -, -, -).
layout(std430, binding = 0) readonly buffer SubBufferTable { ivec4 subBuffers[]; };
layout(std430, binding = 1) readonly buffer SubBuffers { vec4 subBufferPixels[]; };
// Per view: its first sub-buffer and their count.
layout(std430, binding = 2) readonly buffer ViewRanges { ivec2 viewRanges[]; };
uniform ivec2 tiles;
uniform ivec2 tileSize;
uniform vec4 background;  // premultiplied

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, imageSize(outputImage)))) return;
  ivec2 tile = px / tileSize;
  ivec2 local = px - tile * tileSize;
  ivec2 range = viewRanges[tile.y * tiles.x + tile.x];
  vec4 acc = vec4(0.0);
  for (int k = range.x; k < range.x + range.y; ++k) {
    ivec4 r = subBuffers[2 * k];
    ivec2 q = local - r.xy;
    if (q.x < 0 || q.y < 0 || q.x >= r.z || q.y >= r.w) continue;
    vec4 s = subBufferPixels[subBuffers[2 * k + 1].x + q.y * r.z + q.x];
    acc += (1.0 - acc.a) * s;
  }
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

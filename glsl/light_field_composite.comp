#version 450 core
// Final compositing of the brick-based light-field ray caster (thesis §5.3 step 6): per quilt
// pixel, its view's sub-buffers front to back, then the background. As in the thesis, a pixel
// does not test every sub-buffer of its view: the CPU lists, per compositeTile x compositeTile
// tile of each view, the sub-buffers that touch it in order (BrickLightFieldRaycaster,
// compositeTileLists), made once per schedule.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = IMG_OUTPUT, OUTPUT_FORMAT) uniform writeonly image2D outputImage;
// Per sub-buffer, two ivec4: (lo x, lo y, width, height), (offset, -, -, -).
layout(std430, binding = SSBO_LF_SUB_BUFFER_TABLE) readonly buffer SubBufferTable { ivec4 subBuffers[]; };
layout(std430, binding = SSBO_LF_SUB_BUFFERS) readonly buffer SubBuffers { vec4 subBufferPixels[]; };
// Per tile of each view (views in order, tiles row by row): its first entry and count.
layout(std430, binding = SSBO_LF_TILE_RANGES) readonly buffer TileRanges { ivec2 tileRanges[]; };
layout(std430, binding = SSBO_LF_TILE_ENTRIES) readonly buffer TileEntries { int tileEntries[]; };
uniform ivec2 tiles;
uniform ivec2 tileSize;
uniform int compositeTile;
uniform vec4 background;  // premultiplied

void composite(inout vec4 acc, int k, ivec2 local) {
  ivec4 r = subBuffers[2 * k];
  ivec2 q = local - r.xy;
  if (q.x < 0 || q.y < 0 || q.x >= r.z || q.y >= r.w) return;
  acc += (1.0 - acc.a) * subBufferPixels[subBuffers[2 * k + 1].x + q.y * r.z + q.x];
}

void main() {
  ivec2 size = imageSize(outputImage);
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, size))) return;
  ivec2 t = px / tileSize;
  int v = t.y * tiles.x + t.x;
  ivec2 local = px - t * tileSize;
  ivec2 perView = (tileSize + compositeTile - 1) / compositeTile;
  ivec2 ct = local / compositeTile;
  ivec2 range = tileRanges[(v * perView.y + ct.y) * perView.x + ct.x];
  vec4 acc = vec4(0.0);
  for (int i = range.x; i < range.x + range.y; ++i) composite(acc, tileEntries[i], local);
  acc += (1.0 - acc.a) * background;
  imageStore(outputImage, px, acc);
}

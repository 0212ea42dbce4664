#version 450 core
// Lenticular interleaving for Looking Glass panels (docs/lookingglass.md): for every sub-pixel
// of the panel image, the lens phase under it picks the view whose quilt tile it shows.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = TEX_QUILT) uniform sampler2D quilt;
layout(binding = IMG_OUTPUT, OUTPUT_FORMAT) uniform writeonly image2D panel;

uniform ivec2 tiles;        // quilt columns, rows
uniform ivec2 quiltSize;    // pixels
uniform ivec2 tileSize;     // pixels: floor(quiltSize / tiles)
uniform float quiltAspect;  // the aspect each view was rendered with
uniform float displayAspect;
// The lens phase is computed in double: in float, x * pitchU (up to a few hundred) keeps only
// about 1e-5 of its fraction, which moves t * N by 1e-3 and flips views at their boundaries.
uniform double pitchU;
uniform double tiltU;
uniform double subp;
uniform double centerU;
uniform int invView;
uniform int ri;
uniform int bi;
uniform int flipX;
uniform int flipY;
uniform int blendViews;
uniform int nearestSampling;
uniform int cellPattern;  // gen3: CellPatternMode, with cellCount > 0
uniform int cellCount;
uniform vec2 cellOffsets[24];  // cell * 3 + channel, in pixels

// The view fraction t in [0, 1) for lens coordinate a.
float viewFraction(double a) {
  float p = float(a - floor(a));
  return invView != 0 ? 1.0 - p : p;
}

// View n's colour at in-tile position q (0..1, bottom-left origin), the tile fitted into the
// display when the aspects differ (black outside).
vec4 sampleView(int n, vec2 q) {
  if (quiltAspect > displayAspect) {
    q.y = (q.y - 0.5) * quiltAspect / displayAspect + 0.5;
  } else if (quiltAspect < displayAspect) {
    q.x = (q.x - 0.5) * displayAspect / quiltAspect + 0.5;
  }
  if (any(lessThan(q, vec2(0.0))) || any(greaterThan(q, vec2(1.0)))) return vec4(0.0, 0.0, 0.0, 1.0);
  if (flipX != 0) q.x = 1.0 - q.x;
  if (flipY != 0) q.y = 1.0 - q.y;
  ivec2 origin = ivec2(n % tiles.x, n / tiles.x) * tileSize;
  vec2 texel = vec2(origin) + q * vec2(tileSize);
  if (nearestSampling != 0) {
    ivec2 t = clamp(ivec2(floor(texel)), origin, origin + tileSize - 1);
    return texelFetch(quilt, t, 0);
  }
  // Linear, kept inside the tile so that no neighbouring view bleeds in at its edges.
  texel = clamp(texel, vec2(origin) + 0.5, vec2(origin + tileSize) - 0.5);
  return texture(quilt, texel / vec2(quiltSize));
}

vec4 viewColour(float t, vec2 q) {
  int views = tiles.x * tiles.y;
  float x = t * float(views);
  int v0 = min(int(floor(x)), views - 1);
  vec4 c = sampleView(v0, q);
  if (blendViews != 0) c = mix(c, sampleView(min(v0 + 1, views - 1), q), x - floor(x));
  return c;
}

int cellOf(ivec2 px) {
  int c = 0;
  if (cellPattern == 1) c = (px.x + px.y) % 2;
  if (cellPattern == 2) c = px.x % 2;
  if (cellPattern == 3) c = (px.y + 2 * (px.x % 2)) % 4;
  if (cellPattern == 4) c = px.y % 2;
  return c % cellCount;
}

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  ivec2 size = imageSize(panel);
  if (any(greaterThanEqual(px, size))) return;
  vec2 uv = (vec2(px) + 0.5) / vec2(size);  // row 0 is the bottom
  dvec2 duv = (dvec2(px) + 0.5lf) / dvec2(size);
  vec3 rgb;
  if (cellCount > 0) {
    int cell = cellOf(px);
    for (int c = 0; c < 3; ++c) {
      dvec2 o = dvec2(cellOffsets[cell * 3 + c]) / dvec2(size);
      double a = ((duv.x + o.x) + (duv.y + o.y) * tiltU) * pitchU - centerU;
      rgb[c] = viewColour(viewFraction(a), uv)[c];
    }
  } else {
    float t[3];
    for (int k = 0; k < 3; ++k) {
      t[k] = viewFraction((duv.x + double(k) * subp + duv.y * tiltU) * pitchU - centerU);
    }
    rgb = vec3(viewColour(t[ri], uv).r, viewColour(t[1], uv).g, viewColour(t[bi], uv).b);
  }
  imageStore(panel, px, vec4(rgb, 1.0));
}

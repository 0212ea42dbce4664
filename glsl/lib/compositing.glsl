// Sampling and compositing conventions shared by every ray caster (docs/conventions.md §5).

// Global sample phase: samples lie at t_k = k * dt from the ray origin; a segment starting at
// tEntry begins with the first k whose t_k >= tEntry, so skipping never moves a sample.
// The offset of that sample from the segment start is computed in double (k can exceed 2^24,
// and tEntry can be 1e6 while dt is 1e-3); positions then step from the segment start in float.
float firstSampleOffset(float tEntry, double dt) {
  double t = double(tEntry);
  return float(ceil(t / dt) * dt - t);
}
// Samples at offsets s0 + j * dt that lie within [0, len].
int sampleCount(float s0, float len, float dt) {
  return s0 > len ? 0 : int(floor((len - s0) / dt)) + 1;
}

// NaN test on the bits: compilers may fold isnan(x) (x != x) to false under relaxed float rules,
// and a NaN that slips through would clamp to a transfer-function end and be rendered.
bool isNaNBits(float x) { return (floatBitsToUint(x) & 0x7fffffffu) > 0x7f800000u; }

// Opacity of one sample from the optical depth per reference length (the LUT's alpha channel,
// -ln(1 - a)) and stepRatio = dt / reference length: 1 - exp(-sigma * dt), in [0,1] for any depth.
// In float, 1 - exp(-x) keeps no correct digit below x ~ 1e-7 (exp(-x) rounds to 1 - ulp), so
// small depths take the series of -expm1(-x), exact there to float precision.
float sampleAlpha(float opticalDepth, float stepRatio) {
  float x = opticalDepth * stepRatio;
  if (x < 1.0e-2) return x * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0))));
  return 1.0 - exp(-x);
}

// A filtered texel (R value, G validity) to the normalised value through `map` (normalised =
// value * map.x + map.y). With validity, a sample leaning on invalid voxels by more than half an
// 8-bit filtering weight is NaN (skipped); a lighter touch is renormalised over the valid ones
// (the reference renderer does the same).
float mappedValue(vec2 s, vec2 map, bool withValidity) {
  if (!withValidity) return s.r * map.x + map.y;
  if (s.g < 1.0 - 1.0 / 512.0) return uintBitsToFloat(0x7fc00000u);
  return (s.r / s.g) * map.x + map.y;
}

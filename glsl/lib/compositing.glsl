// Sampling and compositing conventions shared by every ray caster (DESIGN §5).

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

// Front-to-back, premultiplied: C += (1 - A) * alpha * c; A += (1 - A) * alpha.
void compositeFrontToBack(inout vec4 acc, vec3 color, float alpha) {
  float w = (1.0 - acc.a) * alpha;
  acc.rgb += w * color;
  acc.a += w;
}

// Sampling and compositing conventions shared by every ray caster (DESIGN §5).

// Global sample phase: samples lie at t_k = k * dt from the ray origin; a segment starting at
// tEntry begins with the first k whose t_k >= tEntry, so skipping never moves a sample.
int firstSampleIndex(float tEntry, float dt) { return int(ceil(tEntry / dt)); }
int lastSampleIndex(float tExit, float dt) { return int(floor(tExit / dt)); }

// Opacity of one sample from the optical depth per reference length (the LUT's alpha channel,
// -ln(1 - a)) and stepRatio = dt / reference length: 1 - exp(-sigma * dt), in [0,1] for any depth.
float sampleAlpha(float opticalDepth, float stepRatio) {
  return 1.0 - exp(-opticalDepth * stepRatio);
}

// Front-to-back, premultiplied: C += (1 - A) * alpha * c; A += (1 - A) * alpha.
void compositeFrontToBack(inout vec4 acc, vec3 color, float alpha) {
  float w = (1.0 - acc.a) * alpha;
  acc.rgb += w * color;
  acc.a += w;
}

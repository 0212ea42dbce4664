// Transfer-function lookup: a 1D LUT texture (N texels, RGBA32F; 1D: linear filtering reads two
// texels, where an N x 1 2D texture reads four) holding colour and the optical depth
// per reference length at normalised values i / (N - 1).
layout(binding = TEX_TRANSFER_FUNCTION) uniform sampler1D transferFunction;
uniform int transferFunctionSize;

// Values outside [0,1] take the end entries (the transfer function is constant beyond its ends).
vec4 classify(float v) {
  float n = float(transferFunctionSize);
  float u = (clamp(v, 0.0, 1.0) * (n - 1.0) + 0.5) / n;
  return texture(transferFunction, u);
}

#ifdef VALUE_BINS
// The 64 bins of the normalised value range in which the transfer function can make a sample
// visible (voxflow::ess::contributesMask, each bin widened by one LUT texel, as the ESS bricks
// are tested): a sample in another bin is transparent, known without the LUT fetch.
uniform uvec2 contributingBins;
bool mayContribute(float v) {
  int b = clamp(int(v * 64.0), 0, 63);
  uint word = b < 32 ? contributingBins.x : contributingBins.y;
  return ((word >> uint(b & 31)) & 1u) != 0u;
}
#endif

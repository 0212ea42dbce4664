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

#version 450 core
// The ray caster's premultiplied image, pixel for pixel, blended over the host's colour with
// (ONE, ONE_MINUS_SRC_ALPHA) by voxflow::vtk::HostRaycaster.
layout(binding = TEX_HOST_IMAGE) uniform sampler2D volumeImage;
uniform ivec2 viewportOrigin;
out vec4 fragColor;

void main() {
  fragColor = texelFetch(volumeImage, ivec2(gl_FragCoord.xy) - viewportOrigin, 0);
}

// Camera rays, computed exactly as voxflow::Camera::ray does on the CPU: perspective rays start
// at the eye, orthographic rays on the near plane; that start is where the global sample phase
// t = 0 lies (DESIGN §5). Uniforms are set by voxflow::gl::setCameraUniforms.
uniform vec3 cameraPosition;
uniform vec3 cameraForward;
uniform vec3 cameraRight;
uniform vec3 cameraUp;
uniform vec2 cameraHalfExtent;  // perspective: tan(fov/2) * (aspect, 1); orthographic: half size
uniform int cameraOrthographic;
uniform float cameraNear;
uniform float cameraFar;

struct CameraRay {
  vec3 origin;
  vec3 direction;  // unit length, world space
  float tNear;     // distance to the near plane along the ray
  float tFar;      // distance to the far plane along the ray
};

CameraRay cameraRay(vec2 ndc) {
  CameraRay ray;
  if (cameraOrthographic == 1) {
    ray.origin = cameraPosition + cameraRight * (ndc.x * cameraHalfExtent.x) +
                 cameraUp * (ndc.y * cameraHalfExtent.y) + cameraForward * cameraNear;
    ray.direction = cameraForward;
    ray.tNear = 0.0;
    ray.tFar = cameraFar - cameraNear;
  } else {
    vec3 d = cameraForward + cameraRight * (ndc.x * cameraHalfExtent.x) +
             cameraUp * (ndc.y * cameraHalfExtent.y);
    ray.origin = cameraPosition;
    ray.direction = normalize(d);
    float cosAngle = dot(ray.direction, cameraForward);
    ray.tNear = cameraNear / cosAngle;
    ray.tFar = cameraFar / cosAngle;
  }
  return ray;
}

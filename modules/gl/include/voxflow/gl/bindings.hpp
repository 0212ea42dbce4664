#pragma once
// Binding points (texture units, image units, shader-storage blocks) shared by C++ and GLSL,
// defined once (issue 16): every program compiled from glsl/ gets each as a #define of the same
// name (gl::Program, expandShaderSource), and C++ binds by these constants, never by a bare
// number. A test (Shaders.BindingPointsAreNamed) keeps bare numbers out of both.
//
// Units are per kind: a texture unit, an image unit and a storage block may share a number.
#define VOXFLOW_SHADER_BINDINGS(X)                                                          \
  /* the ray casters (glsl/lib/raycasting.glsl, transfer_function.glsl, brick_pool.glsl) */ \
  X(TEX_ENTRY_POINTS, 0)                                                                    \
  X(TEX_EXIT_POINTS, 1)                                                                     \
  X(TEX_VOLUME, 2)                                                                          \
  X(TEX_TRANSFER_FUNCTION, 3)                                                               \
  X(TEX_PAGE_TABLE, 4)                                                                      \
  X(TEX_COLOUR, 5)                                                                          \
  X(TEX_BVH_NODES, 6)                                                                       \
  X(TEX_GRADIENT, 7)                                                                        \
  X(TEX_OCTREE_NODES, 8)                                                                    \
  X(IMG_OUTPUT, 0)                                                                          \
  X(IMG_STATISTICS, 1)                                                                      \
  X(SSBO_BVH_NODES, 0)                                                                      \
  X(SSBO_BVH_BOXES, 1)                                                                      \
  X(SSBO_TF_PREFIX, 3)                                                                      \
  /* the light-field caster: brick passes and the composite */                              \
  X(SSBO_LF_JOBS, 0)                                                                        \
  X(SSBO_LF_SUB_BUFFERS, 1)                                                                 \
  X(SSBO_LF_ACTIVE_BRICKS, 2)                                                               \
  X(SSBO_LF_CHUNKS, 4)                                                                      \
  X(SSBO_LF_JOB_OFFSETS, 5)                                                                 \
  X(SSBO_LF_SUB_BUFFER_TABLE, 0)                                                            \
  X(SSBO_LF_TILE_RANGES, 2)                                                                 \
  X(SSBO_LF_TILE_ENTRIES, 3)                                                                \
  /* entry and exit points */                                                               \
  X(IMG_ENTRY_POINTS, 0)                                                                    \
  X(IMG_EXIT_POINTS, 1)                                                                     \
  X(TEX_GEOMETRY_DEPTH, 0)                                                                  \
  X(SSBO_VIEW_CAMERAS, 0)                                                                   \
  /* the Looking Glass swizzler and the host composite */                                   \
  X(TEX_QUILT, 0)                                                                           \
  X(TEX_HOST_IMAGE, 0)                                                                      \
  /* test probes (glsl/tests/) */                                                           \
  X(SSBO_PROBE_POSITIONS, 0)                                                                \
  X(SSBO_PROBE_VALUES, 1)

namespace voxflow::gl::binding {
#define VOXFLOW_DECLARE_BINDING(name, value) inline constexpr unsigned name = value;
VOXFLOW_SHADER_BINDINGS(VOXFLOW_DECLARE_BINDING)
#undef VOXFLOW_DECLARE_BINDING
}  // namespace voxflow::gl::binding

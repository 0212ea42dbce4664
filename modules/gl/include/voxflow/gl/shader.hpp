#pragma once
// GLSL programs from the files of glsl/ (docs/conventions.md §4, §6), embedded in the library at
// build time or read from an override root: `#include "lib/x.glsl"` is expanded, `#define`s are
// inserted after `#version`, and each (files, defines) permutation is compiled once and cached.
// Compile errors are reported against the original file and line. An empty root means the
// embedded shaders.
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "voxflow/gl/objects.hpp"

namespace voxflow::gl {

using ShaderDefines = std::map<std::string, std::string>;

struct SourceLine {
  std::string file;  // path relative to the shader root, or "<defines>"
  int line;          // 1-based
};

struct ExpandedSource {
  std::string text;
  std::vector<SourceLine> lines;  // lines[i] is where line i+1 of `text` came from
  // "file:line" for a line of the expanded text (1-based), or "?" when out of range.
  std::string locate(int expandedLine) const;
};

// Reads `file` (relative to `root`) and expands includes (each file once) and defines.
ExpandedSource expandShaderSource(const std::filesystem::path& root, const std::string& file,
                                  const ShaderDefines& defines);

// Maps "0:12(5): error: ..." (Mesa) or "0(12) : error ..." (NVIDIA) lines of a GL info log to
// "file:line: error: ...".
std::string mapInfoLog(const std::string& log, const ExpandedSource& source);

class Program : public Object {
 public:
  struct Stage {
    GLenum type;       // GL_COMPUTE_SHADER, GL_VERTEX_SHADER, GL_FRAGMENT_SHADER
    std::string file;  // relative to the shader root
  };
  // Throws voxflow::Error (context.file and line set to the first error's origin).
  Program(const std::filesystem::path& root, const std::vector<Stage>& stages,
          const ShaderDefines& defines);
  ~Program();

  void use() const { glUseProgram(id_); }
  // The uniform's location; -1 where the compiler removed an unused one. With strict uniforms
  // (debug builds and the test suite) a name the program's sources do not declare is an error:
  // a typo would otherwise set nothing, silently.
  GLint location(const char* name) const;
  void set(const char* name, int v) const { glProgramUniform1i(id_, location(name), v); }
  void set(const char* name, float v) const { glProgramUniform1f(id_, location(name), v); }
  void set(const char* name, glm::ivec2 v) const;
  void set(const char* name, glm::ivec3 v) const;
  void set(const char* name, glm::vec2 v) const;
  void set(const char* name, glm::vec3 v) const;
  void set(const char* name, glm::vec4 v) const;
  void set(const char* name, const glm::mat3& m) const;
  void set(const char* name, const glm::mat4& m) const;

  // Whether `name` (without an array index or member) is declared as a uniform in the sources.
  bool declares(const std::string& name) const;
  // With strict uniforms: throws naming every active uniform (not a sampler or image, which
  // their layout bindings set, nor a block member) that no set()/location() has named since the
  // program was built, which would hold 0 without a word. dispatchCovering() calls it.
  void requireAllSet() const;
  // Dispatches enough 2D work groups of `localSize` to cover `size` pixels (z = layers).
  void dispatchCovering(glm::ivec3 size, glm::ivec3 localSize) const;
  const std::string& label() const { return label_; }

 private:
  std::string label_;
  std::set<std::string> declared_;          // uniform names in the expanded sources
  mutable std::set<std::string> assigned_;  // names given to location() (strict uniforms only)
};

// Strict uniforms: Program::location throws for undeclared names. On in debug builds; the test
// suite turns it on for every build.
void setStrictUniforms(bool on);
bool strictUniforms();

class ShaderCache {
 public:
  // Where shaders come from: $VOXFLOW_GLSL_DIR (a glsl/ tree, for shader development: edits
  // take effect without a rebuild), else empty: the shaders embedded in the library at build
  // time, so an installed or moved program needs no source tree.
  static std::filesystem::path defaultRoot();
  explicit ShaderCache(std::filesystem::path root = defaultRoot()) : root_(std::move(root)) {}

  std::shared_ptr<Program> get(const std::vector<Program::Stage>& stages,
                               const ShaderDefines& defines = {});
  std::shared_ptr<Program> compute(const std::string& file, const ShaderDefines& defines = {}) {
    return get({{GL_COMPUTE_SHADER, file}}, defines);
  }
  std::size_t size() const { return programs_.size(); }
  std::size_t compileCount() const { return compiles_; }
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
  std::map<std::string, std::shared_ptr<Program>> programs_;
  std::size_t compiles_ = 0;
};

}  // namespace voxflow::gl

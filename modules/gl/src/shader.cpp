#include "voxflow/gl/shader.hpp"

#include "voxflow/gl/bindings.hpp"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include <glm/gtc/type_ptr.hpp>

#include "embedded_shaders.hpp"
#include "voxflow/core/error.hpp"

namespace voxflow::gl {

namespace fs = std::filesystem;

std::string ExpandedSource::locate(int expandedLine) const {
  if (expandedLine < 1 || expandedLine > static_cast<int>(lines.size())) return "?";
  const SourceLine& l = lines[static_cast<std::size_t>(expandedLine - 1)];
  return l.file + ":" + std::to_string(l.line);
}

namespace {

// Where `file` is shown in messages: under the override root, or as the glsl/ file embedded.
std::string shownPath(const fs::path& root, const std::string& file) {
  return root.empty() ? "glsl/" + file : (root / file).string();
}

// The text of `file`: read from `root`, or, for an empty root, from the embedded shaders.
std::optional<std::string> shaderText(const fs::path& root, const std::string& file) {
  if (root.empty()) {
    for (const detail::EmbeddedShader& s : detail::embeddedShaders()) {
      if (s.path == file) return std::string(s.text);
    }
    return std::nullopt;
  }
  std::ifstream in(root / file);
  if (!in) return std::nullopt;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void expandInto(const fs::path& root, const std::string& file, ExpandedSource& out,
                std::set<std::string>& included, const ShaderDefines* defines,
                const SourceLine* includedFrom) {
  const std::optional<std::string> text = shaderText(root, file);
  if (!text) {
    ErrorContext c;
    if (includedFrom) {
      c.file = shownPath(root, includedFrom->file);
      c.line = includedFrom->line;
    } else {
      c.file = shownPath(root, file);
    }
    throw Error(root.empty() ? "shader 'glsl/" + file + "' is not among the shaders built in"
                             : "shader file '" + (root / file).string() + "' not found",
                c, ErrorKind::Backend);
  }
  std::istringstream in(*text);
  included.insert(file);
  static const std::regex includeRe(R"(^\s*#\s*include\s+"([^"]+)\"\s*$)");
  static const std::regex versionRe(R"(^\s*#\s*version\b.*)");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (std::regex_match(line, m, includeRe)) {
      const std::string inc = m[1].str();
      const SourceLine here{file, n};
      if (!included.count(inc)) expandInto(root, inc, out, included, nullptr, &here);
      out.text += "\n";  // keep a line for the directive itself
      out.lines.push_back(here);
      continue;
    }
    out.text += line + "\n";
    out.lines.push_back({file, n});
    if (defines && std::regex_match(line, versionRe)) {
      for (const auto& [k, v] : *defines) {
        out.text += "#define " + k + (v.empty() ? "" : " " + v) + "\n";
        out.lines.push_back({"<defines>", 0});
      }
      // The binding points C++ binds by (voxflow/gl/bindings.hpp), under the same names.
#define VOXFLOW_DEFINE_BINDING(name, value)                        \
  out.text += "#define " #name " " + std::to_string(value) + "\n"; \
  out.lines.push_back({"<bindings>", 0});
      VOXFLOW_SHADER_BINDINGS(VOXFLOW_DEFINE_BINDING)
#undef VOXFLOW_DEFINE_BINDING
      defines = nullptr;
    }
  }
}

}  // namespace

ExpandedSource expandShaderSource(const fs::path& root, const std::string& file,
                                  const ShaderDefines& defines) {
  ExpandedSource out;
  std::set<std::string> included;
  expandInto(root, file, out, included, &defines, nullptr);
  return out;
}

std::string mapInfoLog(const std::string& log, const ExpandedSource& source) {
  static const std::regex mesa(R"(^\s*\d+:(\d+)\(\d+\):\s*(.*)$)");
  static const std::regex nvidia(R"(^\s*\d+\((\d+)\)\s*:\s*(.*)$)");
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, mesa) || std::regex_match(line, m, nvidia)) {
      out += source.locate(std::stoi(m[1].str())) + ": " + m[2].str() + "\n";
    } else if (!line.empty()) {
      out += line + "\n";
    }
  }
  return out;
}

namespace {
ErrorContext firstErrorLocation(const std::string& log, const ExpandedSource& source,
                                const fs::path& root) {
  static const std::regex lineRe(R"(^\s*\d+[:(](\d+)\)?)");
  std::istringstream in(log);
  std::string line;
  ErrorContext c;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, lineRe)) {
      const int l = std::stoi(m[1].str());
      if (l >= 1 && l <= static_cast<int>(source.lines.size())) {
        const SourceLine& s = source.lines[static_cast<std::size_t>(l - 1)];
        c.file = shownPath(root, s.file);
        c.line = s.line;
        return c;
      }
    }
  }
  return c;
}
}  // namespace

namespace {

#ifdef NDEBUG
std::atomic<bool> g_strictUniforms{false};
#else
std::atomic<bool> g_strictUniforms{true};
#endif

// Uniform names declared in GLSL text: "uniform [qualifiers] type name[N];" (blocks skipped).
void collectUniformNames(const std::string& text, std::set<std::string>& out) {
  static const std::regex decl(
      R"(\buniform\s+((?:\w+\s+)+?)(\w+)\s*(?:\[[^\]]*\])?\s*(?:=[^;]*)?;)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), decl); it != std::sregex_iterator();
       ++it) {
    out.insert((*it)[2].str());
  }
}

}  // namespace

void setStrictUniforms(bool on) {
  g_strictUniforms = on;
}
bool strictUniforms() {
  return g_strictUniforms;
}

bool Program::declares(const std::string& name) const {
  const std::string base = name.substr(0, name.find_first_of("[."));
  return declared_.count(base) != 0;
}

GLint Program::location(const char* name) const {
  const GLint loc = glGetUniformLocation(id_, name);
  if (strictUniforms()) {
    if (loc < 0 && !declares(name)) {
      throw Error("uniform '" + std::string(name) + "' is not declared in " + label_ +
                      " (a typo, or a uniform the shader lost)",
                  {}, ErrorKind::Backend);
    }
    const std::string n(name);
    assigned_.insert(n.substr(0, n.find_first_of("[.")));  // an array or struct by its base
  }
  return loc;
}

namespace {
// Samplers and images get their units from layout(binding = ...), not from set().
bool boundByLayout(GLenum type) {
  switch (type) {
    case GL_FLOAT:
    case GL_FLOAT_VEC2:
    case GL_FLOAT_VEC3:
    case GL_FLOAT_VEC4:
    case GL_DOUBLE:
    case GL_DOUBLE_VEC2:
    case GL_DOUBLE_VEC3:
    case GL_DOUBLE_VEC4:
    case GL_INT:
    case GL_INT_VEC2:
    case GL_INT_VEC3:
    case GL_INT_VEC4:
    case GL_UNSIGNED_INT:
    case GL_UNSIGNED_INT_VEC2:
    case GL_UNSIGNED_INT_VEC3:
    case GL_UNSIGNED_INT_VEC4:
    case GL_BOOL:
    case GL_BOOL_VEC2:
    case GL_BOOL_VEC3:
    case GL_BOOL_VEC4:
    case GL_FLOAT_MAT2:
    case GL_FLOAT_MAT3:
    case GL_FLOAT_MAT4:
    case GL_FLOAT_MAT2x3:
    case GL_FLOAT_MAT2x4:
    case GL_FLOAT_MAT3x2:
    case GL_FLOAT_MAT3x4:
    case GL_FLOAT_MAT4x2:
    case GL_FLOAT_MAT4x3:
    case GL_DOUBLE_MAT2:
    case GL_DOUBLE_MAT3:
    case GL_DOUBLE_MAT4:
      return false;
    default:
      return true;
  }
}
}  // namespace

void Program::requireAllSet() const {
  if (!strictUniforms()) return;
  GLint count = 0;
  glGetProgramiv(id_, GL_ACTIVE_UNIFORMS, &count);
  std::string missing;
  for (GLuint i = 0; i < static_cast<GLuint>(count); ++i) {
    char name[256];
    GLint size = 0;
    GLenum type = 0;
    glGetActiveUniform(id_, i, sizeof name, nullptr, &size, &type, name);
    GLint block = -1;
    glGetActiveUniformsiv(id_, 1, &i, GL_UNIFORM_BLOCK_INDEX, &block);
    std::string n(name);
    if (block >= 0 || boundByLayout(type) || n.rfind("gl_", 0) == 0) continue;
    const std::string base = n.size() > 3 && n.ends_with("[0]") ? n.substr(0, n.size() - 3) : n;
    if (assigned_.count(base.substr(0, base.find_first_of("[.")))) continue;
    missing += (missing.empty() ? "" : ", ") + base;
  }
  if (!missing.empty()) {
    throw Error(label_ + " uses uniforms nothing set (they would read 0): " + missing, {},
                ErrorKind::Backend);
  }
}

Program::Program(const fs::path& root, const std::vector<Stage>& stages,
                 const ShaderDefines& defines) {
  for (const Stage& s : stages) label_ += (label_.empty() ? "" : "+") + s.file;
  id_ = glCreateProgram();
  std::vector<GLuint> shaders;
  auto cleanup = [&] {
    for (GLuint s : shaders) glDeleteShader(s);
  };
  for (const Stage& stage : stages) {
    const ExpandedSource src = expandShaderSource(root, stage.file, defines);
    collectUniformNames(src.text, declared_);
    const GLuint sh = glCreateShader(stage.type);
    shaders.push_back(sh);
    const char* text = src.text.c_str();
    glShaderSource(sh, 1, &text, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      GLint len = 0;
      glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &len);
      std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
      glGetShaderInfoLog(sh, len, nullptr, log.data());
      cleanup();
      glDeleteProgram(id_);
      id_ = 0;
      ErrorContext c = firstErrorLocation(log, src, root);
      throw Error("GLSL compile error in " + stage.file + ":\n" + mapInfoLog(log, src), c,
                  ErrorKind::Backend);
    }
    glAttachShader(id_, sh);
  }
  glLinkProgram(id_);
  cleanup();
  GLint ok = 0;
  glGetProgramiv(id_, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(id_, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(std::max(len, 1)), '\0');
    glGetProgramInfoLog(id_, len, nullptr, log.data());
    glDeleteProgram(id_);
    id_ = 0;
    throw Error("GLSL link error in " + label_ + ": " + log, {}, ErrorKind::Backend);
  }
  checkError("building program " + label_);
}

Program::~Program() {
  if (contextAlive() && id_) glDeleteProgram(id_);
}

void Program::set(const char* name, glm::ivec2 v) const {
  glProgramUniform2i(id_, location(name), v.x, v.y);
}
void Program::set(const char* name, glm::ivec3 v) const {
  glProgramUniform3i(id_, location(name), v.x, v.y, v.z);
}
void Program::set(const char* name, glm::vec2 v) const {
  glProgramUniform2f(id_, location(name), v.x, v.y);
}
void Program::set(const char* name, glm::vec3 v) const {
  glProgramUniform3f(id_, location(name), v.x, v.y, v.z);
}
void Program::set(const char* name, glm::vec4 v) const {
  glProgramUniform4f(id_, location(name), v.x, v.y, v.z, v.w);
}
void Program::set(const char* name, const glm::mat3& m) const {
  glProgramUniformMatrix3fv(id_, location(name), 1, GL_FALSE, glm::value_ptr(m));
}
void Program::set(const char* name, const glm::mat4& m) const {
  glProgramUniformMatrix4fv(id_, location(name), 1, GL_FALSE, glm::value_ptr(m));
}

void Program::dispatchCovering(glm::ivec3 size, glm::ivec3 localSize) const {
  requireAllSet();
  use();
  const glm::ivec3 groups = (size + localSize - 1) / localSize;
  glDispatchCompute(static_cast<GLuint>(groups.x), static_cast<GLuint>(groups.y),
                    static_cast<GLuint>(groups.z));
  checkError("dispatching " + label_);
}

fs::path ShaderCache::defaultRoot() {
  if (const char* env = std::getenv("VOXFLOW_GLSL_DIR"); env && *env) return env;
  return {};  // the embedded shaders
}

std::shared_ptr<Program> ShaderCache::get(const std::vector<Program::Stage>& stages,
                                          const ShaderDefines& defines) {
  std::string key;
  for (const auto& s : stages) key += std::to_string(s.type) + ":" + s.file + ";";
  for (const auto& [k, v] : defines) key += k + "=" + v + ";";
  auto it = programs_.find(key);
  if (it != programs_.end()) return it->second;
  auto program = std::make_shared<Program>(root_, stages, defines);
  ++compiles_;
  programs_[key] = program;
  return program;
}

}  // namespace voxflow::gl

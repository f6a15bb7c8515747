#include "render/shader.h"

#include <glm/gtc/type_ptr.hpp>

#include <vector>

#include "core/util/error.h"

namespace pd::render {
namespace {

GLuint compile(GLenum type, const std::string& label, const std::string& src) {
  GLuint s = glCreateShader(type);
  const char* text = src.c_str();
  glShaderSource(s, 1, &text, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<size_t>(len) + 1, '\0');
    glGetShaderInfoLog(s, len, nullptr, log.data());
    glDeleteShader(s);
    throw_error("shader " + label, std::string("compile failed: ") + log.data());
  }
  return s;
}

}  // namespace

ShaderProgram::ShaderProgram(const std::string& vertex_name, const std::string& fragment_name)
    : ShaderProgram(from_source(vertex_name + "+" + fragment_name, embedded_shader(vertex_name),
                                embedded_shader(fragment_name))) {}

ShaderProgram ShaderProgram::from_source(const std::string& label, const std::string& vertex_src,
                                         const std::string& fragment_src) {
  GLuint vs = compile(GL_VERTEX_SHADER, label + " (vertex)", vertex_src);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, label + " (fragment)", fragment_src);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  glLinkProgram(p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(p, GL_INFO_LOG_LENGTH, &len);
    std::vector<char> log(static_cast<size_t>(len) + 1, '\0');
    glGetProgramInfoLog(p, len, nullptr, log.data());
    glDeleteProgram(p);
    throw_error("shader " + label, std::string("link failed: ") + log.data());
  }
  ShaderProgram out;
  out.program_ = p;
  return out;
}

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}
ShaderProgram::ShaderProgram(ShaderProgram&& o) noexcept
    : program_(o.program_), locations_(std::move(o.locations_)) {
  o.program_ = 0;
}
ShaderProgram& ShaderProgram::operator=(ShaderProgram&& o) noexcept {
  if (this != &o) {
    if (program_) glDeleteProgram(program_);
    program_ = o.program_;
    locations_ = std::move(o.locations_);
    o.program_ = 0;
  }
  return *this;
}

void ShaderProgram::use() const { glUseProgram(program_); }

GLint ShaderProgram::location(const char* name) {
  auto it = locations_.find(name);
  if (it != locations_.end()) return it->second;
  GLint loc = glGetUniformLocation(program_, name);
  locations_.emplace(name, loc);
  return loc;
}

void ShaderProgram::set(const char* name, int v) { glUniform1i(location(name), v); }
void ShaderProgram::set(const char* name, float v) { glUniform1f(location(name), v); }
void ShaderProgram::set(const char* name, const glm::vec2& v) { glUniform2fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::vec3& v) { glUniform3fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::mat4& v) {
  glUniformMatrix4fv(location(name), 1, GL_FALSE, glm::value_ptr(v));
}
void ShaderProgram::set_vec3_array(const char* name, const float* xyz, int count) {
  glUniform3fv(location(name), count, xyz);
}

}  // namespace pd::render

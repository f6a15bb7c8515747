// GLSL programs. Sources are embedded from assets/shaders/ at build time.
#pragma once
#include <glm/glm.hpp>

#include <string>
#include <unordered_map>

#include "render/gl.h"

namespace pd::render {

// Source text of assets/shaders/<name> (e.g. "mesh.vert"); throws pd::Error if unknown.
const std::string& embedded_shader(const std::string& name);

class ShaderProgram {
 public:
  ShaderProgram() = default;
  // Compiles and links; throws pd::Error with the driver's log and the shader names.
  ShaderProgram(const std::string& vertex_name, const std::string& fragment_name);
  static ShaderProgram from_source(const std::string& label, const std::string& vertex_src,
                                   const std::string& fragment_src);
  ~ShaderProgram();
  ShaderProgram(ShaderProgram&& o) noexcept;
  ShaderProgram& operator=(ShaderProgram&& o) noexcept;
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  bool valid() const { return program_ != 0; }
  void use() const;
  GLuint id() const { return program_; }
  void set(const char* name, int v);
  void set(const char* name, float v);
  void set(const char* name, const glm::vec2& v);
  void set(const char* name, const glm::vec3& v);
  void set(const char* name, const glm::mat4& v);
  void set_vec3_array(const char* name, const float* xyz, int count);

 private:
  GLint location(const char* name);
  GLuint program_ = 0;
  std::unordered_map<std::string, GLint> locations_;
};

}  // namespace pd::render

#include "render/gl.h"

#include "core/util/error.h"

namespace pd::render {

void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  std::string name;
  switch (e) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    default: name = "GL error " + std::to_string(e);
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  throw_error(std::string("OpenGL: ") + where, name);
}

}  // namespace pd::render

// The one place render/ and ui/ include OpenGL from: the 3.3+ core profile
// prototypes (GL_GLEXT_PROTOTYPES is set by the pd_render target; the calls
// resolve through GLVND's libOpenGL for both GLX and EGL contexts).
#pragma once
#include <GL/glcorearb.h>

#include <string>

namespace pd::render {

// Throws pd::Error naming `where` when glGetError reports an error.
void check_gl(const char* where);

}  // namespace pd::render

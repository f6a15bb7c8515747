// Offscreen render target: colour RGBA8 + depth, optionally multisampled
// (resolved on read-back). Read-back gives rows top to bottom.
#pragma once
#include "render/gl.h"
#include "render/image.h"

namespace pd::render {

class Framebuffer {
 public:
  Framebuffer(int width, int height, int samples = 1);  // throws pd::Error if incomplete
  ~Framebuffer();
  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
  void bind();  // binds for drawing and sets the viewport to the full target
  RgbaImage read();
  // Copies the colour (single-sample targets) to the default framebuffer at (x, y)
  // (GL convention) and leaves the default framebuffer bound.
  void blit_to_default(int x, int y);
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_, samples_;
  GLuint fbo_ = 0, color_ = 0, depth_ = 0;
  GLuint resolve_fbo_ = 0, resolve_color_ = 0;
};

// Reads the currently bound draw framebuffer's region (x, y from the bottom-left
// as GL does) into an image with rows top to bottom.
RgbaImage read_pixels(int x, int y, int width, int height);

}  // namespace pd::render

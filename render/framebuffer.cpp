#include "render/framebuffer.h"

#include <algorithm>
#include <cstring>

#include "core/util/error.h"

namespace pd::render {

namespace {
void make_target(int w, int h, int samples, bool with_depth, GLuint& fbo, GLuint& color, GLuint& depth) {
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &color);
  glBindRenderbuffer(GL_RENDERBUFFER, color);
  if (samples > 1)
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
  else
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
  if (with_depth) {
    glGenRenderbuffers(1, &depth);
    glBindRenderbuffer(GL_RENDERBUFFER, depth);
    if (samples > 1)
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    else
      glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
  }
  GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw_error("offscreen framebuffer " + std::to_string(w) + "x" + std::to_string(h),
                "incomplete (status " + std::to_string(status) + ")");
}
}  // namespace

Framebuffer::Framebuffer(int width, int height, int samples)
    : width_(width), height_(height), samples_(std::max(1, samples)) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw_error("offscreen framebuffer", "size " + std::to_string(width) + "x" + std::to_string(height) +
                                             " out of range (1..16384)");
  if (samples_ > 1) {
    GLint max_samples = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    samples_ = std::min(samples_, static_cast<int>(max_samples));
  }
  make_target(width, height, samples_, true, fbo_, color_, depth_);
  if (samples_ > 1) {
    GLuint unused = 0;
    make_target(width, height, 1, false, resolve_fbo_, resolve_color_, unused);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

Framebuffer::~Framebuffer() {
  GLuint fbos[] = {fbo_, resolve_fbo_};
  GLuint rbs[] = {color_, depth_, resolve_color_};
  glDeleteFramebuffers(2, fbos);
  glDeleteRenderbuffers(3, rbs);
}

void Framebuffer::bind() {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
}

void Framebuffer::blit_to_default(int x, int y) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  if (samples_ > 1) {  // resolve into the single-sample target first
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, width_, height_, x, y, x + width_, y + height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

RgbaImage Framebuffer::read() {
  if (samples_ > 1) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
  } else {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  }
  RgbaImage img = read_pixels(0, 0, width_, height_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  return img;
}

RgbaImage read_pixels(int x, int y, int width, int height) {
  RgbaImage img;
  img.width = width;
  img.height = height;
  img.rgba.resize(static_cast<size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(x, y, width, height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
  // GL rows are bottom to top: flip.
  const size_t row = static_cast<size_t>(width) * 4;
  std::vector<uint8_t> tmp(row);
  for (int r = 0; r < height / 2; ++r) {
    uint8_t* a = img.rgba.data() + r * row;
    uint8_t* b = img.rgba.data() + (height - 1 - r) * row;
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
  return img;
}

}  // namespace pd::render

#include "render/gpu_buffer.h"

namespace pd::render {

GpuBuffer::~GpuBuffer() {
  if (id_) glDeleteBuffers(1, &id_);
}

void GpuBuffer::set_bytes(const void* data, size_t bytes) {
  cpu_.resize(bytes);
  if (bytes) std::memcpy(cpu_.data(), data, bytes);
  dirty_ = true;
}

void GpuBuffer::bind_and_upload() {
  if (!id_) glGenBuffers(1, &id_);
  glBindBuffer(target_, id_);
  if (!dirty_) return;
  if (gpu_bytes_ == cpu_.size() && gpu_bytes_ > 0) {
    glBufferSubData(target_, 0, static_cast<GLsizeiptr>(cpu_.size()), cpu_.data());
  } else {
    glBufferData(target_, static_cast<GLsizeiptr>(cpu_.size()), cpu_.empty() ? nullptr : cpu_.data(),
                 GL_DYNAMIC_DRAW);
    gpu_bytes_ = cpu_.size();
  }
  dirty_ = false;
  ++uploads_;
}

GpuTexture::~GpuTexture() {
  if (id_) glDeleteTextures(1, &id_);
}

void GpuTexture::set(int width, int height, std::vector<uint8_t> rgba) {
  width_ = width;
  height_ = height;
  cpu_ = std::move(rgba);
  dirty_ = true;
}

unsigned GpuTexture::upload_and_id() {
  if (empty()) return 0;
  bind_and_upload(0);
  glBindTexture(GL_TEXTURE_2D, 0);
  return id_;
}

void GpuTexture::bind_and_upload(int unit) {
  glActiveTexture(GL_TEXTURE0 + unit);
  if (!id_) {
    glGenTextures(1, &id_);
    glBindTexture(GL_TEXTURE_2D, id_);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  glBindTexture(GL_TEXTURE_2D, id_);
  if (dirty_) {
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width_, height_, 0, GL_RGBA, GL_UNSIGNED_BYTE, cpu_.data());
    dirty_ = false;
  }
}

VertexArray::~VertexArray() {
  if (id_) glDeleteVertexArrays(1, &id_);
}
void VertexArray::bind() {
  if (!id_) glGenVertexArrays(1, &id_);
  glBindVertexArray(id_);
}

}  // namespace pd::render

// Managed GPU buffers: the CPU copy is set any time (marks the buffer dirty);
// the upload happens on the GL thread at draw time, only when dirty.
#pragma once
#include <cstdint>
#include <cstring>
#include <vector>

#include "render/gl.h"

namespace pd::render {

class GpuBuffer {
 public:
  explicit GpuBuffer(GLenum target = GL_ARRAY_BUFFER) : target_(target) {}
  ~GpuBuffer();
  GpuBuffer(const GpuBuffer&) = delete;
  GpuBuffer& operator=(const GpuBuffer&) = delete;

  template <class T>
  void set(const std::vector<T>& data) {
    set_bytes(data.data(), data.size() * sizeof(T));
  }
  void set_bytes(const void* data, size_t bytes);
  size_t bytes() const { return cpu_.size(); }
  bool dirty() const { return dirty_; }
  // Creates the GL buffer if needed, uploads when dirty, leaves it bound to its target.
  void bind_and_upload();
  GLuint id() const { return id_; }
  int upload_count() const { return uploads_; }  // how many times data went to the GPU

 private:
  GLenum target_;
  GLuint id_ = 0;
  size_t gpu_bytes_ = 0;
  std::vector<uint8_t> cpu_;
  bool dirty_ = false;
  int uploads_ = 0;
};

// An RGBA8 2D texture with the same dirty-flag discipline.
class GpuTexture {
 public:
  GpuTexture() = default;
  ~GpuTexture();
  GpuTexture(const GpuTexture&) = delete;
  GpuTexture& operator=(const GpuTexture&) = delete;
  // rgba: width*height*4 bytes, rows top to bottom.
  void set(int width, int height, std::vector<uint8_t> rgba);
  void bind_and_upload(int unit);
  // Uploads when changed and returns the GL name (for drawing it as an ImGui image); 0 when empty.
  unsigned upload_and_id();
  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return width_ == 0; }

 private:
  GLuint id_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> cpu_;
  bool dirty_ = false;
};

// A vertex array object, created lazily on the GL thread.
class VertexArray {
 public:
  VertexArray() = default;
  ~VertexArray();
  VertexArray(const VertexArray&) = delete;
  VertexArray& operator=(const VertexArray&) = delete;
  void bind();

 private:
  GLuint id_ = 0;
};

}  // namespace pd::render

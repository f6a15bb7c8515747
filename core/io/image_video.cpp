// The video writer (see image.h): OpenCV's FFmpeg backend, a temporary file renamed into place.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/io/image.h"
#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// A temporary name in the same folder that keeps the extension (FFmpeg picks the container by it).
fs::path temporary_path(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  fs::path tmp = target.parent_path() / ("." + target.stem().string() + ".partial-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(counter++) + target.extension().string());
  return tmp;
}

}  // namespace

struct VideoWriter::Impl {
  std::string path;
  fs::path tmp;
  int width = 0, height = 0;
  cv::VideoWriter writer;
  std::string codec;
  int frames = 0;
  bool finished = false;
  cv::Mat bgr;
};

bool VideoWriter::is_video_path(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".mp4" || e == ".avi";
}

VideoWriter::VideoWriter(const std::string& path, int width, int height, double fps) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.width = width;
  m.height = height;
  const std::string ext = lower_extension(path);
  if (ext != ".mp4" && ext != ".avi") throw_error(path, "a video file must end in .mp4 or .avi");
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw_error(path, "video size " + std::to_string(width) + "x" + std::to_string(height) + " outside 16..8192 pixels");
  if (width % 2 || height % 2)
    throw_error(path, "video size " + std::to_string(width) + "x" + std::to_string(height) +
                          " must be even in both directions (4:2:0 video)");
  if (!std::isfinite(fps) || fps <= 0 || fps > 240) throw_error(path, "frame rate must be in (0, 240] frames/s");
  fs::path target(path);
  std::error_code ec;
  if (fs::is_directory(target, ec)) throw_error(path, "is a directory (expected a video file)");
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw_error(path, "cannot create its folder: " + ec.message());
  }
  m.tmp = temporary_path(target);
  const std::vector<std::string> codecs = ext == ".mp4" ? std::vector<std::string>{"avc1", "mp4v"} : std::vector<std::string>{"MJPG"};
  for (const std::string& c : codecs) {
    m.writer.open(m.tmp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps,
                  cv::Size(width, height), true);
    if (m.writer.isOpened()) {
      m.codec = c;
      break;
    }
    fs::remove(m.tmp, ec);
  }
  if (!m.writer.isOpened())
    throw_error(path, "cannot open a video encoder (OpenCV's FFmpeg backend has none of the codecs for " + ext + ")");
}

VideoWriter::~VideoWriter() {
  if (!impl_ || impl_->finished) return;
  impl_->writer.release();
  std::error_code ec;
  fs::remove(impl_->tmp, ec);
}

void VideoWriter::write(const ImageU8& f) {
  Impl& m = *impl_;
  if (m.finished) throw_error(m.path, "the video was already finished");
  if (f.width != m.width || f.height != m.height)
    throw_error(m.path, "frame " + std::to_string(m.frames) + " is " + std::to_string(f.width) + "x" +
                            std::to_string(f.height) + ", the video " + std::to_string(m.width) + "x" +
                            std::to_string(m.height));
  if ((f.channels != 1 && f.channels != 3 && f.channels != 4) ||
      f.data.size() != size_t(f.width) * f.height * f.channels)
    throw_error(m.path, "frame " + std::to_string(m.frames) + " is not a 1, 3 or 4 channel image of its size");
  cv::Mat src(f.height, f.width, CV_8UC(f.channels), const_cast<uint8_t*>(f.data.data()));
  if (f.channels == 3) cv::cvtColor(src, m.bgr, cv::COLOR_RGB2BGR);
  else if (f.channels == 4) cv::cvtColor(src, m.bgr, cv::COLOR_RGBA2BGR);
  else cv::cvtColor(src, m.bgr, cv::COLOR_GRAY2BGR);
  m.writer.write(m.bgr);
  ++m.frames;
}

void VideoWriter::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  if (m.frames == 0) throw_error(m.path, "no frame was written");
  m.writer.release();
  std::error_code ec;
  if (!fs::exists(m.tmp, ec) || fs::file_size(m.tmp, ec) == 0) {
    fs::remove(m.tmp, ec);
    throw_error(m.path, "the encoder wrote nothing (disk full?)");
  }
  fs::rename(m.tmp, m.path, ec);
  if (ec) {
    fs::remove(m.tmp);
    throw_error(m.path, "cannot replace file: " + ec.message());
  }
  m.finished = true;
}

const std::string& VideoWriter::codec() const { return impl_->codec; }
int VideoWriter::frames() const { return impl_->frames; }

}  // namespace pd

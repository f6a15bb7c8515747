// Images (torch-free): the 8-bit image type, PNG/JPEG files, image folders and video
// frames, the working crop of the fitting pipeline. Implemented in core/io/image_io.cpp
// (OpenCV underneath, not exposed: library pd_image); the torch conversions are in
// core/io/image_io.h.
// Pixel coordinates: x right, y down, the centre of pixel (column i, row j) is at
// (i, j) (OpenCV's and OpenPose's convention).
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pd {

// 8-bit interleaved image, rows top to bottom. channels 1 (grey), 3 (RGB) or 4 (RGBA).
struct ImageU8 {
  int width = 0, height = 0, channels = 0;
  std::vector<uint8_t> data;  // height*width*channels
  bool empty() const { return data.empty(); }
  uint8_t at(int x, int y, int c = 0) const { return data[(size_t(y) * width + x) * channels + c]; }
  uint8_t& at(int x, int y, int c = 0) { return data[(size_t(y) * width + x) * channels + c]; }
};

// Reads PNG/JPEG/... as RGB (3 channels), or keeping its channels as stored
// (grey stays 1, RGBA stays 4, 16-bit is scaled to 8) when `keep_channels`; with
// `keep_channels` a 16-bit file whose values all fit 0..255 (a 0/1 mask, label ids)
// keeps its values instead. Throws pd::Error naming the path when it is missing, a
// directory, empty, not a readable image, or above 100 megapixels (checked from the
// PNG/JPEG header before decoding).
ImageU8 load_image(const std::string& path, bool keep_channels = false);
// Writes PNG (or JPEG by extension) atomically. 1, 3 (RGB) or 4 (RGBA) channels.
void save_image(const std::string& path, const ImageU8& image);

// Similarity transform from original pixels to crop pixels: u' = scale*u + dx.
struct CropTransform {
  double scale = 1.0, dx = 0.0, dy = 0.0;
  int size = 0;  // the crop is size x size
  std::array<double, 2> to_crop(double u, double v) const { return {scale * u + dx, scale * v + dy}; }
  std::array<double, 2> to_original(double u, double v) const { return {(u - dx) / scale, (v - dy) / scale}; }
};

// Square box around `box` = {x0, y0, x1, y1} (original pixels), side = margin * max(w, h),
// same centre, resized to `size` (FACTS: margin 1.2, size 256 or 512).
CropTransform person_crop(const std::array<double, 4>& box, int size, double margin = 1.2);
// Resamples `image` into the crop (bilinear for colour, nearest when `nearest`, e.g. masks;
// outside the image: zero).
ImageU8 apply_crop(const ImageU8& image, const CropTransform& crop, bool nearest = false);
// Nearest/bilinear resize.
ImageU8 resize_image(const ImageU8& image, int width, int height, bool nearest = false);
// Images of the same height and channel count side by side, left to right, `gap` pixels of
// `gap_value` between them (pd::Error naming the sizes otherwise).
ImageU8 concat_horizontal(const std::vector<ImageU8>& images, int gap = 0, uint8_t gap_value = 255);

// Image folder: the image files (png, jpg, jpeg, bmp, tif, tiff, webp) sorted by name.
std::vector<std::string> list_image_folder(const std::string& dir);
// Video: frame count (as reported by the container, or counted when unknown).
int video_frame_count(const std::string& path);
// One frame (0-based) as RGB. Throws pd::Error for an unreadable file or a frame out of range.
ImageU8 read_video_frame(const std::string& path, int index);
bool is_video_file(const std::string& path);  // by extension: mp4, avi, mov, mkv, webm, m4v

// Writes a video (implemented in core/io/image_video.cpp, OpenCV's FFmpeg backend), the one
// video writer. By extension: .mp4 is H.264 ('avc1') where the FFmpeg build has an H.264
// encoder (Debian 12: libx264), else MPEG-4 Part 2 ('mp4v'); .avi is Motion JPEG. Frames
// go to a temporary file next to `path`, renamed over it by finish(): an unfinished writer
// (an error, a cancelled render) removes the temporary file and leaves `path` as it was.
// pd::Error naming the path: another extension, an odd width or height (4:2:0 video needs
// even sizes), a size outside 16..8192, fps outside (0, 240], no codec that opens, a frame
// of another size, a failed write or rename.
class VideoWriter {
 public:
  VideoWriter(const std::string& path, int width, int height, double fps);
  ~VideoWriter();  // without finish(): the temporary file is removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  // One frame: width x height, 3 channels (RGB), 4 (RGBA: alpha dropped) or 1 (grey).
  void write(const ImageU8& frame);
  // Closes the file and renames it over `path`. pd::Error when no frame was written.
  void finish();
  const std::string& codec() const;  // fourcc used: "avc1", "mp4v" or "MJPG"
  int frames() const;                // frames written so far
  static bool is_video_path(const std::string& path);  // .mp4 or .avi (what the writer writes)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pd

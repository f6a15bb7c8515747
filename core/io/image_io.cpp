#include "core/io/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/util/error.h"
#include "core/util/files.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

ImageU8 from_mat_bgr(const cv::Mat& m_in, bool values = false) {
  cv::Mat m = m_in;
  if (m.depth() == CV_16U) {
    double lo = 0, hi = 0;
    if (values) cv::minMaxLoc(m.reshape(1), &lo, &hi);
    // A 16-bit mask or label map (values 0/1, ids 0..19) keeps its values; images are scaled.
    m.convertTo(m, CV_8U, values && hi <= 255 ? 1.0 : 1.0 / 257.0);
  }
  else if (m.depth() != CV_8U) m.convertTo(m, CV_8U);
  cv::Mat out;
  if (m.channels() == 3) cv::cvtColor(m, out, cv::COLOR_BGR2RGB);
  else if (m.channels() == 4) cv::cvtColor(m, out, cv::COLOR_BGRA2RGBA);
  else out = m.clone();
  ImageU8 img;
  img.width = out.cols;
  img.height = out.rows;
  img.channels = out.channels();
  img.data.resize(size_t(img.width) * img.height * img.channels);
  for (int y = 0; y < out.rows; ++y)
    std::memcpy(img.data.data() + size_t(y) * img.width * img.channels, out.ptr(y), size_t(img.width) * img.channels);
  return img;
}

cv::Mat to_mat(const ImageU8& img) {
  int type = CV_8UC(img.channels);
  cv::Mat m(img.height, img.width, type);
  for (int y = 0; y < img.height; ++y)
    std::memcpy(m.ptr(y), img.data.data() + size_t(y) * img.width * img.channels, size_t(img.width) * img.channels);
  return m;
}

void check_image(const ImageU8& img, const std::string& where) {
  if (img.width <= 0 || img.height <= 0 || (img.channels != 1 && img.channels != 3 && img.channels != 4) ||
      img.data.size() != size_t(img.width) * img.height * img.channels)
    throw_error(where, "invalid image (expected width, height > 0, 1/3/4 channels and matching data size)");
}

// What load_image checks before decoding: width and height from a PNG (IHDR) or JPEG (first
// SOF) header, {-1, -1} when the bytes are neither or the header is cut short; for a JPEG, also
// the number of scans and, when libjpeg would not find a frame header, why.
struct HeaderInfo {
  int64_t width = -1, height = -1;
  bool jpeg = false;
  int64_t scans = 0;    // JPEG start-of-scan markers before the end-of-image marker
  std::string problem;  // JPEG: non-empty when there is no frame header libjpeg would read
};

// The JPEG markers are walked as libjpeg (jdmarker.c, next_marker / read_markers) walks them, so
// that the size checked is the size libjpeg decodes: bytes before a marker are skipped, so are
// 0xFF fill bytes and stuffed 0xFF 0x00 pairs; RSTn and TEM carry no length; a segment length
// under 2 skips only the length field (APPn, COM); the first SOF0/1/2/9/10 gives the frame size.
// After a start of scan, its entropy-coded data runs to the next marker other than RSTn.
HeaderInfo header_info(const std::string& b) {
  auto u8 = [&](size_t i) { return static_cast<int64_t>(static_cast<uint8_t>(b[i])); };
  HeaderInfo info;
  if (b.size() >= 24 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && b.compare(12, 4, "IHDR") == 0) {
    info.width = (u8(16) << 24) | (u8(17) << 16) | (u8(18) << 8) | u8(19);
    info.height = (u8(20) << 24) | (u8(21) << 16) | (u8(22) << 8) | u8(23);
    return info;
  }
  if (b.size() < 3 || u8(0) != 0xff || u8(1) != 0xd8) return info;
  info.jpeg = true;
  const size_t n = b.size();
  size_t p = 2;
  for (;;) {
    // next_marker: skip to an 0xFF, swallow the fill bytes; 0xFF 0x00 is data, not a marker.
    while (p < n && u8(p) != 0xff) ++p;
    while (p < n && u8(p) == 0xff) ++p;
    if (p >= n) break;
    const int64_t marker = u8(p++);
    if (marker == 0x00) continue;
    if ((marker >= 0xd0 && marker <= 0xd7) || marker == 0x01) continue;  // RSTn, TEM: no length
    if (marker == 0xd9) break;                                            // EOI
    const bool sof_read = marker == 0xc0 || marker == 0xc1 || marker == 0xc2 || marker == 0xc9 || marker == 0xca;
    const bool sof_other = marker >= 0xc3 && marker <= 0xcf && marker != 0xc4 && marker != 0xcc && !sof_read;
    const bool has_length = sof_read || marker == 0xc4 || marker == 0xcc || marker == 0xda || marker == 0xdb ||
                            marker == 0xdc || marker == 0xdd || (marker >= 0xe0 && marker <= 0xef) || marker == 0xfe;
    if (info.width < 0) {
      // Before the frame header: whatever libjpeg stops at.
      if (marker == 0xd8) info.problem = "a second start-of-image marker comes first";
      else if (sof_other) info.problem = "the frame header is SOF" + std::to_string(marker - 0xc0) + ", a JPEG process libjpeg does not decode";
      else if (marker == 0xda) info.problem = "image data (a start of scan) comes first";
      else if (!has_length) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0xFF%02X", static_cast<unsigned>(marker));
        info.problem = std::string("an unknown marker ") + hex + " comes first";
      }
      if (!info.problem.empty()) return info;
    } else if (!has_length) {
      break;  // libjpeg stops here (an error or a second SOI) after what came before
    }
    if (p + 2 > n) break;
    const size_t len = static_cast<size_t>((u8(p) << 8) | u8(p + 1));
    if (sof_read && info.width < 0) {
      if (p + 7 > n) break;
      info.height = (u8(p + 3) << 8) | u8(p + 4);
      info.width = (u8(p + 5) << 8) | u8(p + 6);
    }
    if (marker == 0xda) ++info.scans;  // its entropy-coded data: skipped by the marker search
    p += std::max<size_t>(len, 2);
  }
  if (info.width < 0 && info.problem.empty())
    info.problem = "the file has none (truncated or corrupt)";
  return info;
}

// True when the bytes start like a format load_image reads (PNG, JPEG, BMP, TIFF, WebP): any
// other bytes are refused before OpenCV probes its other decoders (some of them take seconds on
// a few hundred bytes of garbage).
bool known_image_signature(const std::string& b) {
  auto starts = [&](const char* s, size_t n, size_t at = 0) { return b.size() >= at + n && b.compare(at, n, s, n) == 0; };
  return starts("\x89PNG\r\n\x1a\n", 8) || starts("\xff\xd8\xff", 3) || starts("BM", 2) || starts("II*\0", 4) ||
         starts("MM\0*", 4) || (starts("RIFF", 4) && starts("WEBP", 4, 8));
}

// Largest image load_image accepts (width x height pixels).
constexpr int64_t kMaxImagePixels = 100'000'000;
// Most scans a JPEG may have (libjpeg's default progressive script writes 10 for colour, 6 for
// grey; a baseline JPEG has 1 to 4).
constexpr int64_t kMaxJpegScans = 100;

void check_pixel_limit(int64_t w, int64_t h, const std::string& path) {
  // Each side first: a header's 2^32 - 1 x 2^32 - 1 would overflow the product.
  if (w > kMaxImagePixels || h > kMaxImagePixels || w * h > kMaxImagePixels)
    throw_error(path, "image is " + std::to_string(w) + "x" + std::to_string(h) + " (" +
                          std::to_string(std::llround(double(w) * double(h) / 1e6)) + " megapixels), above the limit of " +
                          std::to_string(kMaxImagePixels / 1000000) + " megapixels: downscale it first");
}

}  // namespace

ImageU8 load_image(const std::string& path, bool keep_channels) {
  if (!fs::exists(path)) throw_error(path, "file not found");
  std::string bytes = read_file(path);  // pd::Error for a directory
  if (bytes.empty()) throw_error(path, "the file is empty (0 bytes), expected an image");
  if (!known_image_signature(bytes)) throw_error(path, "not a readable image (expected PNG, JPEG, BMP, TIFF or WebP)");
  const HeaderInfo header = header_info(bytes);
  if (header.jpeg && !header.problem.empty())
    throw_error(path, "not a readable JPEG (expected a frame header, SOF0/1/2/9/10, before the image data): " +
                          header.problem);
  if (header.width >= 0) {
    if (header.width == 0 || header.height == 0)
      throw_error(path, "the image header declares a zero-size image (" + std::to_string(header.width) + "x" +
                            std::to_string(header.height) + ")");
    check_pixel_limit(header.width, header.height, path);
  }
  if (header.jpeg) {
    // A JPEG of one flat colour still needs about 0.01 byte per pixel: a header declaring over
    // 1000 pixels per byte of file is a cut or corrupt file, which libjpeg would decode in full
    // (grey where the data is missing), ~1 s for a 600-byte file declaring 15 megapixels.
    if (header.width * header.height > 1000 * static_cast<int64_t>(bytes.size()))
      throw_error(path, "the JPEG header declares " + std::to_string(header.width) + "x" + std::to_string(header.height) +
                            " pixels for a file of " + std::to_string(bytes.size()) + " bytes: truncated or corrupt");
    // libjpeg goes over the whole image's coefficients once per scan: a scan of 11 bytes costs
    // ~0.3 ms per megapixel, so many tiny scans on a large frame would take minutes.
    if (header.scans > kMaxJpegScans)
      throw_error(path, "the JPEG has " + std::to_string(header.scans) + " scans, more than the limit of " +
                            std::to_string(kMaxJpegScans) + " (encoders write about 10): corrupt or hostile file");
  }
  std::vector<uchar> buf(bytes.begin(), bytes.end());
  cv::Mat m;
  try {
    m = cv::imdecode(buf, keep_channels ? cv::IMREAD_UNCHANGED : cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw_error(path, "cannot decode image (" + e.err + ")");
  }
  if (m.empty() || m.cols <= 0 || m.rows <= 0)
    throw_error(path, "not a readable image (expected PNG, JPEG, BMP, TIFF or WebP)");
  check_pixel_limit(m.cols, m.rows, path);
  return from_mat_bgr(m, /*values=*/keep_channels);
}

void save_image(const std::string& path, const ImageU8& image) {
  check_image(image, path);
  cv::Mat m = to_mat(image), bgr;
  if (image.channels == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  else if (image.channels == 4) cv::cvtColor(m, bgr, cv::COLOR_RGBA2BGRA);
  else bgr = m;
  std::string ext = lower_ext(path);
  if (ext.empty()) ext = ".png";
  std::vector<uchar> buf;
  if (!cv::imencode(ext, bgr, buf)) throw_error(path, "cannot encode image with extension '" + ext + "'");
  write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

torch::Tensor image_to_tensor(const ImageU8& image) {
  check_image(image, "image_to_tensor");
  auto t = torch::from_blob(const_cast<uint8_t*>(image.data.data()), {image.height, image.width, image.channels},
                            torch::kUInt8);
  return t.permute({2, 0, 1}).to(torch::kFloat32).div(255.0f).contiguous();
}

ImageU8 tensor_to_image(const torch::Tensor& chw) {
  if (chw.dim() != 3) throw_error("tensor_to_image", "expected a (C,H,W) tensor");
  auto t = chw.detach().to(torch::kFloat32).clamp(0, 1).mul(255.0f).round().to(torch::kUInt8).permute({1, 2, 0}).contiguous();
  ImageU8 img;
  img.channels = int(t.size(2));
  img.height = int(t.size(0));
  img.width = int(t.size(1));
  img.data.assign(t.data_ptr<uint8_t>(), t.data_ptr<uint8_t>() + t.numel());
  check_image(img, "tensor_to_image");
  return img;
}

CropTransform person_crop(const std::array<double, 4>& box, int size, double margin) {
  if (size <= 0) throw_error("person_crop", "crop size must be positive");
  double w = box[2] - box[0], h = box[3] - box[1];
  if (!(w > 0 || h > 0)) throw_error("person_crop", "empty person box");
  double side = margin * std::max(w, h);
  double cx = 0.5 * (box[0] + box[2]), cy = 0.5 * (box[1] + box[3]);
  CropTransform c;
  c.size = size;
  c.scale = size / side;
  c.dx = -(cx - 0.5 * side) * c.scale;
  c.dy = -(cy - 0.5 * side) * c.scale;
  return c;
}

ImageU8 apply_crop(const ImageU8& image, const CropTransform& crop, bool nearest) {
  check_image(image, "apply_crop");
  cv::Mat src = to_mat(image);
  double s = crop.scale;
  if (!nearest && s < 0.75) {
    // Strong downscale: area-average first so the bilinear warp does not alias.
    int w = std::max(1, int(std::lround(image.width * s))), h = std::max(1, int(std::lround(image.height * s)));
    cv::Mat small;
    cv::resize(src, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    src = small;
    s = crop.scale * double(image.width) / w;  // small px -> crop px
  }
  cv::Mat A = (cv::Mat_<double>(2, 3) << s, 0, crop.dx, 0, s, crop.dy);
  cv::Mat out;
  int interp = nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR;
  cv::warpAffine(src, out, A, cv::Size(crop.size, crop.size), interp, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  ImageU8 r;
  r.width = out.cols;
  r.height = out.rows;
  r.channels = image.channels;
  r.data.resize(size_t(r.width) * r.height * r.channels);
  for (int y = 0; y < out.rows; ++y)
    std::memcpy(r.data.data() + size_t(y) * r.width * r.channels, out.ptr(y), size_t(r.width) * r.channels);
  return r;
}

ImageU8 concat_horizontal(const std::vector<ImageU8>& images, int gap, uint8_t gap_value) {
  if (images.empty()) throw_error("concat_horizontal", "no images");
  ImageU8 r;
  r.height = images[0].height;
  r.channels = images[0].channels;
  for (const auto& im : images) {
    if (im.height != r.height || im.channels != r.channels)
      throw_error("concat_horizontal", "images differ in height or channels (" + std::to_string(im.width) + "x" +
                                           std::to_string(im.height) + "x" + std::to_string(im.channels) + " vs height " +
                                           std::to_string(r.height) + ", " + std::to_string(r.channels) + " channels)");
    r.width += im.width;
  }
  r.width += gap * int(images.size() - 1);
  r.data.assign(size_t(r.width) * r.height * r.channels, gap_value);
  int x0 = 0;
  for (const auto& im : images) {
    for (int y = 0; y < r.height; ++y)
      std::memcpy(&r.data[(size_t(y) * r.width + x0) * r.channels], &im.data[size_t(y) * im.width * im.channels],
                  size_t(im.width) * im.channels);
    x0 += im.width + gap;
  }
  return r;
}

ImageU8 resize_image(const ImageU8& image, int width, int height, bool nearest) {
  check_image(image, "resize_image");
  cv::Mat out;
  int interp = nearest ? cv::INTER_NEAREST : (width < image.width ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::resize(to_mat(image), out, cv::Size(width, height), 0, 0, interp);
  ImageU8 r;
  r.width = width;
  r.height = height;
  r.channels = image.channels;
  r.data.resize(size_t(width) * height * r.channels);
  for (int y = 0; y < height; ++y)
    std::memcpy(r.data.data() + size_t(y) * width * r.channels, out.ptr(y), size_t(width) * r.channels);
  return r;
}

std::vector<std::string> list_image_folder(const std::string& dir) {
  if (!fs::is_directory(dir)) throw_error(dir, "not a folder");
  static const char* kExt[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"};
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = lower_ext(e.path().string());
    if (std::find(std::begin(kExt), std::end(kExt), ext) != std::end(kExt)) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

bool is_video_file(const std::string& path) {
  static const char* kExt[] = {".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v"};
  std::string ext = lower_ext(path);
  return std::find(std::begin(kExt), std::end(kExt), ext) != std::end(kExt);
}

int video_frame_count(const std::string& path) {
  if (!fs::exists(path)) throw_error(path, "file not found");
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) throw_error(path, "not a readable video");
  int n = int(cap.get(cv::CAP_PROP_FRAME_COUNT));
  if (n > 0) return n;
  // No frame count in the container (or a file OpenCV opened through its
  // image-sequence backend): count decodable frames; none means not a video.
  n = 0;
  cv::Mat f;
  while (cap.read(f) && !f.empty()) ++n;
  if (n == 0) throw_error(path, "not a readable video (no frame could be decoded)");
  return n;
}

ImageU8 read_video_frame(const std::string& path, int index) {
  if (!fs::exists(path)) throw_error(path, "file not found");
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) throw_error(path, "not a readable video");
  if (index < 0) throw_error(path, "frame index must be >= 0");
  cv::Mat f;
  // Seeking is unreliable in some containers: read sequentially.
  for (int i = 0; i <= index; ++i)
    if (!cap.read(f)) throw_error(path, "frame " + std::to_string(index) + " out of range (video has " +
                                            std::to_string(i) + " frames)");
  return from_mat_bgr(f);
}

}  // namespace pd

#include "core/io/image_sequence.h"

#include <algorithm>
#include <climits>
#include <cstring>
#include <filesystem>
#include <set>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

int parse_int(const std::string& s, const std::string& where, const std::string& text) {
  if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
    throw_error(where, "expected frames as A:B or A:B:S (non-negative integers, B may be empty), got '" + text + "'");
  return std::stoi(s);
}

ImageU8 rgb_of(const cv::Mat& bgr) {
  cv::Mat rgb;
  if (bgr.channels() == 1) cv::cvtColor(bgr, rgb, cv::COLOR_GRAY2RGB);
  else if (bgr.channels() == 4) cv::cvtColor(bgr, rgb, cv::COLOR_BGRA2RGB);
  else cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  if (rgb.depth() != CV_8U) rgb.convertTo(rgb, CV_8U, rgb.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  ImageU8 img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.channels = 3;
  img.data.resize(size_t(img.width) * img.height * 3);
  for (int y = 0; y < rgb.rows; ++y) std::memcpy(img.data.data() + size_t(y) * img.width * 3, rgb.ptr(y), size_t(img.width) * 3);
  return img;
}

}  // namespace

FrameRange parse_frame_range(const std::string& text, const std::string& where) {
  FrameRange r;
  const size_t c1 = text.find(':');
  if (c1 == std::string::npos)
    throw_error(where, "expected frames as A:B or A:B:S (first:last[:stride], last inclusive), got '" + text + "'");
  const size_t c2 = text.find(':', c1 + 1);
  const std::string a = text.substr(0, c1);
  const std::string b = text.substr(c1 + 1, c2 == std::string::npos ? std::string::npos : c2 - c1 - 1);
  r.first = a.empty() ? 0 : parse_int(a, where, text);
  r.last = b.empty() ? -1 : parse_int(b, where, text);
  if (c2 != std::string::npos) {
    r.stride = parse_int(text.substr(c2 + 1), where, text);
    if (r.stride < 1) throw_error(where, "the stride must be at least 1, got '" + text + "'");
  }
  if (r.last >= 0 && r.last < r.first) throw_error(where, "the last frame is before the first in '" + text + "'");
  return r;
}

int frame_number_of(const std::string& file_name) {
  const std::string stem = fs::path(file_name).stem().string();
  size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  if (end == 0) return -1;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  const std::string digits = stem.substr(begin, end - begin);
  // Leading zeros are fine (12-digit OpenPose numbers); the value must fit an int.
  const size_t nz = digits.find_first_not_of('0');
  if (nz != std::string::npos && digits.size() - nz > 9) return -1;
  return nz == std::string::npos ? 0 : std::stoi(digits.substr(nz));
}

struct FrameSequence::Decoder {
  cv::VideoCapture cap;
  int next = 0;  // position the next read() of `cap` returns
};

FrameSequence::FrameSequence(const std::string& path) : path_(path) {
  if (!fs::exists(path)) throw_error(path, "not found (expected a video file or a folder of images)");
  if (fs::is_directory(path)) {
    files_ = list_image_folder(path);
    if (files_.empty()) throw_error(path, "the folder holds no image (png, jpg, jpeg, bmp, tif, tiff, webp)");
    std::set<int> seen;
    bool numbered = true;
    for (const auto& f : files_) {
      const int n = frame_number_of(f);
      if (n < 0 || !seen.insert(n).second) {
        numbered = false;
        break;
      }
    }
    for (size_t i = 0; i < files_.size(); ++i) numbers_.push_back(numbered ? frame_number_of(files_[i]) : int(i));
    return;
  }
  is_video_ = true;
  const int n = video_frame_count(path);
  for (int i = 0; i < n; ++i) numbers_.push_back(i);
}

FrameSequence::~FrameSequence() = default;

std::string FrameSequence::name(int position) const {
  if (is_video_) return "frame " + std::to_string(number(position));
  return fs::path(files_.at(size_t(position))).filename().string();
}

std::vector<int> FrameSequence::select(const FrameRange& range, const std::string& where) const {
  std::vector<int> out;
  const int last = range.last < 0 ? size() - 1 : std::min(range.last, size() - 1);
  for (int p = std::max(0, range.first); p <= last; p += std::max(1, range.stride)) out.push_back(p);
  if (out.empty())
    throw_error(where, "selects no frame: frames " + std::to_string(range.first) + ".." +
                           (range.last < 0 ? std::string("end") : std::to_string(range.last)) + " of a sequence of " +
                           std::to_string(size()) + " frames (" + path_ + ")");
  return out;
}

ImageU8 FrameSequence::read(int position) {
  if (position < 0 || position >= size())
    throw_error(path_, "frame position " + std::to_string(position) + " out of range (the sequence has " +
                           std::to_string(size()) + " frames)");
  if (!is_video_) return load_image(files_[size_t(position)]);
  if (!decoder_ || position < decoder_->next) {
    decoder_ = std::make_unique<Decoder>();
    decoder_->cap.open(path_);
    if (!decoder_->cap.isOpened()) throw_error(path_, "not a readable video");
  }
  cv::Mat f;
  while (decoder_->next <= position) {
    if (!decoder_->cap.read(f) || f.empty()) {
      decoder_.reset();
      throw_error(path_, "frame " + std::to_string(position) + " could not be decoded (truncated or corrupt video?)");
    }
    ++decoder_->next;
  }
  return rgb_of(f);
}

std::map<int, std::string> numbered_images(const std::string& dir) {
  std::map<int, std::string> out;
  for (const auto& f : list_image_folder(dir)) {
    const int n = frame_number_of(f);
    if (n < 0) continue;
    auto [it, fresh] = out.emplace(n, f);
    if (!fresh)
      throw_error(dir, "two files have frame number " + std::to_string(n) + ": " + fs::path(it->second).filename().string() +
                           " and " + fs::path(f).filename().string() + " (one file per frame expected)");
  }
  return out;
}

std::map<int, std::string> openpose_folder(const std::string& dir, const std::string& name) {
  if (!fs::is_directory(dir)) throw_error(dir, "not a folder (expected OpenPose's per-frame keypoint files)");
  static const std::string kSuffix = "_keypoints.json";
  // <name>_<12 digits>_keypoints.json (a video through OpenPose), else <image stem>_keypoints.json
  // (an image folder through OpenPose) numbered like the images.
  std::map<std::string, std::map<int, std::string>> by_video;
  std::map<int, std::string> by_image;
  std::vector<std::string> entries;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) entries.push_back(e.path().string());
  std::sort(entries.begin(), entries.end());
  for (const auto& p : entries) {
    const std::string f = fs::path(p).filename().string();
    if (f.size() <= kSuffix.size() || f.compare(f.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) continue;
    const std::string stem = f.substr(0, f.size() - kSuffix.size());
    const size_t us = stem.rfind('_');
    const std::string digits = us == std::string::npos ? "" : stem.substr(us + 1);
    if (digits.size() == 12 && digits.find_first_not_of("0123456789") == std::string::npos) {
      const int n = frame_number_of(digits);
      if (n >= 0) by_video[stem.substr(0, us)][n] = p;
      continue;
    }
    const int n = frame_number_of(stem);
    if (n < 0) continue;
    auto [it, fresh] = by_image.emplace(n, p);
    if (!fresh)
      throw_error(dir, "two keypoint files have frame number " + std::to_string(n) + ": " +
                           fs::path(it->second).filename().string() + " and " + f);
  }
  if (!name.empty()) {
    auto it = by_video.find(name);
    if (it == by_video.end())
      throw_error(dir, "no keypoint file named " + name + "_<12-digit frame>_keypoints.json");
    return it->second;
  }
  if (by_video.size() > 1) {
    std::string names;
    for (const auto& [n, files] : by_video) names += (names.empty() ? "" : ", ") + n;
    throw_error(dir, "holds the keypoints of several videos (" + names + "): name the one to use");
  }
  if (by_video.size() == 1) return by_video.begin()->second;
  if (by_image.empty())
    throw_error(dir, "holds no OpenPose keypoint file (<name>_<12-digit frame>_keypoints.json or <image>_keypoints.json)");
  return by_image;
}

}  // namespace pd

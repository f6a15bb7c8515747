// Frame sequences (torch-free; OpenCV underneath, library pd_image): a video given as a video
// file (whatever OpenCV's readers decode: MP4, AVI, MOV, ...) or as a folder of images, read
// frame by frame, and the per-frame side files of a video matched to its frames by number:
// cloth masks in a folder, OpenPose keypoints in a folder of `<name>_<12-digit frame>_keypoints.json`
// (what OpenPose's --write_json writes, frames numbered from 0).
//
// Frame numbers: a video file's frames are numbered 0, 1, ... in decoding order. An image
// folder's frame is numbered by the last run of digits in its file name when every file has
// one and no two share it (frame_000017.png -> 17), otherwise by its place in name order.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/io/image.h"

namespace pd {

// Which frames to use: first..last (frame positions, inclusive; last -1 = the end), every
// `stride`-th.
struct FrameRange {
  int first = 0, last = -1, stride = 1;
};
// Parses "A:B", "A:B:S", "A:" or ":B" (the CLI's --frames); pd::Error naming `where` otherwise.
FrameRange parse_frame_range(const std::string& text, const std::string& where);

class FrameSequence {
 public:
  // A video file or an image folder. pd::Error naming the path when it is neither, is empty, or
  // holds no decodable frame.
  explicit FrameSequence(const std::string& path);
  ~FrameSequence();
  FrameSequence(const FrameSequence&) = delete;
  FrameSequence& operator=(const FrameSequence&) = delete;

  const std::string& path() const { return path_; }
  bool is_video() const { return is_video_; }
  int size() const { return int(numbers_.size()); }
  // Frame number of the frame at `position` (see the file comment) and a name for messages
  // ("frame 17" or the image's file name).
  int number(int position) const { return numbers_.at(size_t(position)); }
  std::string name(int position) const;
  // The positions `range` selects (in order); pd::Error naming `where` when it selects none.
  std::vector<int> select(const FrameRange& range, const std::string& where) const;
  // The frame at `position` as RGB. Reading forward (the next position, or a later one) decodes
  // on from the last frame read; going back reopens the video. pd::Error naming the file and
  // the frame when it cannot be decoded.
  ImageU8 read(int position);

 private:
  std::string path_;
  bool is_video_ = false;
  std::vector<std::string> files_;  // image folder: the files in name order
  std::vector<int> numbers_;
  struct Decoder;
  std::unique_ptr<Decoder> decoder_;
};

// The last run of decimal digits in a file name's stem ("cam0_000017_cloth" -> 17), -1 when it
// has none (or the run does not fit an int).
int frame_number_of(const std::string& file_name);

// Image files of `dir` by frame number (frame_number_of); pd::Error naming both files when two
// share a number, or `dir` when it is not a folder. Files without a number are ignored.
std::map<int, std::string> numbered_images(const std::string& dir);

// OpenPose's per-frame keypoint files in `dir`: `<name>_<12 digits>_keypoints.json` by frame
// number. pd::Error naming `dir` when it is not a folder, holds no such file, or mixes several
// videos' names (pass `name` to pick one).
std::map<int, std::string> openpose_folder(const std::string& dir, const std::string& name = "");

}  // namespace pd

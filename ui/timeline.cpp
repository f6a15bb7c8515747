#include "ui/timeline.h"

#include <algorithm>
#include <cmath>

namespace pd::ui {

void PlaybackClock::set_length(int frames, double fps) {
  frames_ = std::max(frames, 0);
  fps_ = std::isfinite(fps) && fps > 0 ? fps : 30.0;
  if (!(time_ >= 0 && time_ < duration())) time_ = 0.0;
  if (frames_ == 0) playing_ = false;
}

void PlaybackClock::play() {
  if (frames_ == 0) return;
  if (!loop_ && frame() == frames_ - 1) time_ = 0.0;
  playing_ = true;
}

void PlaybackClock::set_speed(double speed) {
  speed_ = std::isnan(speed) ? 1.0 : std::clamp(speed, kMinSpeed, kMaxSpeed);
}

double PlaybackClock::clamp_time(double t) const {
  if (frames_ == 0 || !std::isfinite(t) || t < 0) return 0.0;
  // The start of the last frame at most: a time at or past the end shows the last frame.
  return std::min(t, (frames_ - 1) / fps_);
}

void PlaybackClock::seek(int frame) { time_ = frames_ ? std::clamp(frame, 0, frames_ - 1) / fps_ : 0.0; }

void PlaybackClock::seek_seconds(double t) { time_ = clamp_time(t); }

void PlaybackClock::step(int frames) {
  if (frames_ == 0) return;
  int f = frame() + frames;
  if (loop_) f = ((f % frames_) + frames_) % frames_;
  seek(f);
}

bool PlaybackClock::advance(double dt) {
  if (!playing_ || frames_ == 0 || !(dt > 0)) return false;
  const int before = frame();
  double t = time_ + std::min(dt, 3600.0) * speed_;
  if (t >= duration()) {
    if (loop_) {
      t = std::fmod(t, duration());
    } else {
      t = (frames_ - 1) / fps_;
      playing_ = false;
    }
  }
  time_ = t;
  return frame() != before;
}

int PlaybackClock::frame() const {
  if (frames_ == 0) return 0;
  // The small slack keeps seek(i) on frame i when i / fps * fps rounds just below i.
  const int f = static_cast<int>(std::floor(time_ * fps_ + 1e-9));
  return std::clamp(f, 0, frames_ - 1);
}

}  // namespace pd::ui

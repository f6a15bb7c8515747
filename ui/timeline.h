// A playback clock for timelines (torch-free, no ImGui): wall time in, frame index out, at a
// speed, with pause, scrub and loop. The pose-sequence player (ui/pose.h) drives one; any other
// timeline (a video) can reuse it. Time is in seconds of the sequence, frame i covers
// [i / fps, (i + 1) / fps).
#pragma once

namespace pd::ui {

class PlaybackClock {
 public:
  static constexpr double kMinSpeed = 0.25, kMaxSpeed = 4.0;

  // A sequence of `frames` frames (>= 0) at `fps` (> 0, else 30). Keeps the time when it still
  // falls inside; else back to frame 0. Pauses when there are no frames.
  void set_length(int frames, double fps);
  int num_frames() const { return frames_; }
  double fps() const { return fps_; }
  double duration() const { return frames_ / fps_; }  // seconds

  void play();   // from the start when a non-looping clock stands at its end
  void pause() { playing_ = false; }
  void toggle() { playing_ ? pause() : play(); }
  bool playing() const { return playing_; }
  void set_speed(double speed);  // clamped to [kMinSpeed, kMaxSpeed]; NaN: 1
  double speed() const { return speed_; }
  void set_loop(bool loop) { loop_ = loop; }
  bool loop() const { return loop_; }

  // Scrub: shows frame `frame` (clamped to the sequence); playing or paused stays as it was.
  void seek(int frame);
  void seek_seconds(double t);  // clamped to [0, duration)
  void step(int frames);        // seek(frame() + frames), wrapping when looping

  // `dt` seconds of wall time passed (negative or NaN: none): while playing the time moves by
  // dt * speed; past the end it wraps (loop) or stops on the last frame and pauses. Returns
  // whether the frame index changed.
  bool advance(double dt);

  double time() const { return time_; }
  int frame() const;  // floor(time * fps), in [0, num_frames - 1]; 0 when empty

 private:
  double clamp_time(double t) const;
  int frames_ = 0;
  double fps_ = 30.0, speed_ = 1.0, time_ = 0.0;
  bool playing_ = false, loop_ = true;
};

}  // namespace pd::ui

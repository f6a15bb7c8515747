// The timeline of an opened video session (`pointdrape fit-video`; ui/session.cpp opens it): every
// frame of the video with its cloth mask, keypoints and fitted body, played or scrubbed. Showing
// a frame puts its image, mask and keypoints into the image view (AppState::overlays, through the
// frame's fitted camera) and its fitted pose on the body, so the outfit re-drapes on it. No ImGui
// (the panel is in ui/panel_session.cpp).
#pragma once
#include <chrono>
#include <map>
#include <memory>
#include <string>

#include "core/fit/video_fit.h"
#include "core/io/image_sequence.h"
#include "ui/timeline.h"

namespace pd::ui {

struct AppState;

struct VideoTimeline {
  std::shared_ptr<const VideoFit> fit;      // null: the open session is not a video
  std::shared_ptr<FrameSequence> frames;    // the video, opened on the first frame shown
  std::map<int, std::string> masks;         // mask files by frame number (the fit's mask folder)
  PlaybackClock clock;                      // over fit->frames
  int shown = -1;                           // the frame shown (-1: none since the open)
  std::string message;                      // about the frame shown ("skipped: ...")
  std::chrono::steady_clock::time_point last_tick{};
  bool ticking = false;
};

// Called by open_session with the session's video.json (null: clears the timeline). Shows the
// session's reference frame. pd::Error when the video cannot be opened (the session stays usable).
void open_video_timeline(AppState& s, const nlohmann::json& video);
// Shows frame `index` (clamped) of the video: its image, mask and keypoints in the image view,
// its fitted pose on the body (a skipped frame: the image only, and why it was skipped).
void show_video_frame(AppState& s, int index);
// Once per frame: advances the clock by the wall time since the last call (at most 0.25 s) and
// shows its frame when that changed.
void update_video_timeline(AppState& s);
bool video_playing(const AppState& s);

}  // namespace pd::ui

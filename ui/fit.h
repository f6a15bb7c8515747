// The Input step's "Fit" (ui/fit.cpp): body fit, then outfit fit of the photo, mask and
// keypoints as a pd::Job; the body and the outfit cloud update live; at the end the session is
// saved and opened (open_session).
#pragma once
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "core/util/job.h"

namespace pd::ui {

struct AppState;

struct FitChannels;  // ui/fit.cpp: the snapshots the fit publishes into (torch-side types)
struct FitRun {
  // persisted
  std::string image, mask, keypoints;  // "" = the bundled sample (assets/samples/)
  std::string out_dir;                 // session folder written at the end ("" = <state dir>/last_fit)
  // A video (fit-video): the video file or image folder, the folders of its cloth masks and
  // OpenPose keypoints, the frame range ("first:last:stride", "" = all), masks propagated to the
  // frames without one.
  std::string video, video_masks, video_keypoints, video_frames;
  bool video_propagate = true;
  // runtime
  std::string outfit_config;           // "" = assets/configs/fit_outfit.json (tests: a short schedule)
  std::vector<float> body_loss, outfit_loss;  // one entry per published state (loss plots)
  int body_stage = 0, outfit_iteration = 0, outfit_total = 0;
  bool outfit_refining = false;        // the fit is in its refinement phase (one code)
  long outfit_updates = 0;             // outfit clouds shown during the running fit
  std::deque<std::chrono::steady_clock::time_point> update_times;  // for updates/s
  double outfit_updates_per_s = 0.0;
  std::string last_out_dir;            // where the running / last fit writes its session
  bool reported = true;                // the last job's end was handled
  std::shared_ptr<FitChannels> channels;  // before `job`: the job's thread ends first
  Job job;
};

void start_fit(AppState& s);   // throws pd::Error when a fit is running or no body is loaded
// The video fit (core/fit/video_fit.h) of FitRun's video fields as the same job: the body of
// each tracked frame updates live; at the end the session (with its video timeline) opens.
void start_video_fit(AppState& s);
void cancel_fit(AppState& s);
void update_fit(AppState& s);  // once per frame
bool fit_running(const AppState& s);

}  // namespace pd::ui

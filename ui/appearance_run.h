// The Appearance step (ui/appearance_run.cpp): captures the outfit's look from the open fit
// session (a photo's or a video's) as a pd::Job - the session's capture folder, then the
// capture trainer from the shipped renderer prior (core/appearance/capture_train.h). While it
// runs the trainer's latest render is shown next to its target frame, with the loss and SSIM
// plotted; Cancel keeps a checkpoint that Resume continues from; at the end the appearance
// opens in the viewport's live neural render (ui/neural_view.h).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/io/image.h"
#include "core/util/job.h"

namespace pd {
struct CapturePreview;
}

namespace pd::ui {

struct AppState;

struct AppearanceRun {
  std::string session;   // "" = the open session (AppState::session.dir)
  std::string out;       // "" = <session>.appearance.pt beside the session folder
  int iterations = 600;  // the trainer's steps (the config's 3000 is the full capture)
  int size = 256;        // training frame width
  int frames = 24;       // a video session: at most this many frames
  bool open_when_done = true;
  // runtime
  std::vector<float> loss, ssim;  // per preview: the batch loss and the shown frame's SSIM
  float heldout_ssim = -1;
  int iteration = 0, total = 0;
  ImageU8 render, target;          // the latest preview
  unsigned long preview_version = 0;  // bumped when render/target change (textures re-upload)
  unsigned long preview_seen = 0;
  std::string running_out;          // the file the running / last job writes
  std::string last_summary, last_error;
  std::string pending_summary;     // written by the job, taken when it ends
  std::string resume_checked_out;  // appearance_can_resume's cache: the output checked,
  bool resume_checked_running = false, resume_available = false;  // the job's state then, the answer
  bool reported = true;
  std::shared_ptr<Snapshot<CapturePreview>> previews;  // before `job`: the job's thread ends first
  Job job;
};

// The session and output file a capture would use now (the defaults resolved); pd::Error when
// no session is open or named.
std::string appearance_session(const AppState& s);
std::string appearance_out(const AppState& s);
// Starts the capture (`resume`: continue from the output's checkpoint). pd::Error when one runs,
// no session is given, or the numbers are out of range.
void start_appearance(AppState& s, bool resume);
void cancel_appearance(AppState& s);
// The output's checkpoint exists. Looked up on disk only when the output path or the job's
// running state changed since the last call (the panel asks every frame).
bool appearance_can_resume(AppState& s);
// Once per frame: takes the trainer's previews; at the end the summary (or the error modal) and
// the appearance opened in the neural view.
void update_appearance(AppState& s);
bool appearance_running(const AppState& s);

}  // namespace pd::ui

// The persisted part of AppState <-> ui_state.json in pd::state_dir(): window size, body file,
// pose, view options, camera, current step (by name), outfit code, dataset folder, fit inputs,
// overlay options.
#pragma once
#include <string>

namespace pd::ui {

struct AppState;

// Persisted state <-> JSON text. from_json ignores unknown keys and keeps
// defaults for missing or malformed ones (and says which in the log).
std::string state_to_json(const AppState& s);
void state_from_json(AppState& s, const std::string& json_text);
void save_state(const AppState& s);  // atomic; no-op when s.state_file is empty
void load_state(AppState& s);        // missing file: defaults; bad file: defaults + warning

// Autosave, once per frame: writes the state (atomically) when it differs from the last one
// written, at most once per kAutosavePeriodS; a killed app loses at most that much. `now_s`:
// a monotonic clock in seconds. Returns true when it wrote. No-op without a state file.
// The autosave also keeps the photo's unsaved mask and keypoint edits (recovery/ beside the
// state file: edited_mask.png, edited_keypoints.json, recovery.json naming the photo), removed
// when there are none.
constexpr double kAutosavePeriodS = 2.0;
bool autosave_state(AppState& s, double now_s);
// After the photo inputs loaded: the edits a killed app left for this photo (and frame) replace
// the imported mask / keypoints (marked edited). Returns true when it restored something.
bool restore_recovered_edits(AppState& s);

std::string default_state_file();  // pd::state_dir()/ui_state.json

}  // namespace pd::ui

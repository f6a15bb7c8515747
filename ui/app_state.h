// The GUI's shared state: what every panel reads and edits. Panels (one file
// each, ui/panel_*.cpp) draw from and write to AppState; the viewport turns it
// into a render::Scene. The persisted part is saved as JSON in pd::state_dir().
#pragma once
#include <array>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/garment/dataset_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "render/camera.h"
#include "render/layers.h"
#include "ui/drape_worker.h"

namespace pd::ui {

// State of a workflow step (left panel), as DESIGN.md describes.
enum class StepState { NotStarted, Running, Done, Stale };

struct ViewOptions {
  bool show_body = true;
  bool show_points = false;  // the posed body's 8192 drape points (draping-network input)
  bool show_skeleton = false;
  bool color_body_by_part = false;
  render::PointColoring point_coloring = render::PointColoring::Part;
  float point_size_px = 3.0f;
  std::array<float, 3> background{0.16f, 0.17f, 0.19f};
  bool show_outfit = true;  // the draped outfit points (Outfit step)
  bool image_view = true;   // with a session image: look through the session camera (else orbit)
};

// The Outfit step: the outfit code, its live drape on the posed body (ui/outfit.cpp).
struct OutfitState {
  // persisted
  std::vector<float> code;  // the outfit code as the sliders show it (the network projects it into the unit ball)
  std::string model_path;   // "" = the shipped model (assets/models/drape_default.pt)
  unsigned long random_seed = 1;  // next "Random outfit" seed
  // runtime
  bool allow_other_body = false;  // load without the body-fingerprint check (the user chose "use it anyway")
  int training_index = -1;        // training outfit the code came from (-1: edited / random)
  unsigned long code_version = 0; // incremented on every code change (set_outfit_code)
  DrapeModelInfo model;           // facts of the loaded (or failed) model
  std::string model_key;          // model_path + body it was requested for
  unsigned long model_generation = 0, result_generation = 0;
  unsigned long posted_code_version = ~0ul, posted_pose_version = ~0ul;
  unsigned long last_request = 0;  // id of the last request sent
  std::vector<float> points;      // the latest drape (N*3); the fitted session cloud before the first one
  unsigned long points_version = 0;
  double last_drape_ms = 0.0;     // wall time of the last drape
  double drapes_per_s = 0.0;      // drapes finished in the last second
  double sustained_drapes_per_s = 0.0;  // back-to-back rate (what a moving slider gets)
  std::string error;              // last model/drape error, shown in the panel
};

// The dataset browser step (ui/dataset.cpp): a garment dataset folder, one sample shown.
struct DatasetBrowser {
  std::string folder;        // persisted: the last folder opened
  std::string folder_input;  // the text field
  bool opened = false;
  std::vector<std::string> ids, classes;  // outfits of the open dataset
  int outfit = 0, pose = 0;
  OutfitData data;           // the current outfit with all its samples (vertices + points)
  std::string data_id;       // id `data` holds
  GarmentFrame frame;        // the shown sample
  unsigned long frame_version = 0;
  bool show_garment = true, show_points = true;
  std::string error;         // shown in the panel
};

// The Input step's "Fit" (ui/fit.cpp): body fit then outfit fit of a photo as a pd::Job.
struct FitChannels;  // ui/fit.cpp: the snapshots the fit publishes into (torch-side types)
struct FitRun {
  // persisted
  std::string image, mask, keypoints;  // "" = the bundled sample (assets/samples/)
  std::string out_dir;                 // session folder written at the end ("" = <state dir>/last_fit)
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

// A fit session opened with --session DIR (ui/session.cpp): photo, mask, keypoints, camera.
struct SessionView {
  std::string dir;           // the open session folder ("" = none)
  std::string error;         // the last open error (also in the modal)
  Camera camera;  // the session camera in original-image pixels
  int image_width = 0, image_height = 0;
  std::vector<uint8_t> image_rgba;   // the photo
  std::vector<uint8_t> mask_rgba;    // the cloth mask, tinted, alpha = mask (empty: none)
  std::vector<float> keypoints_px;   // K*3: x, y, confidence (original-image pixels)
  std::vector<float> keypoints_world;  // K*3 on the camera rays at the body's depth (drawn by the overlay)
  std::vector<float> fitted_points;  // the fitted outfit cloud from outfit.ply
  std::vector<float> code;           // the fitted outfit code
  BodyParams body;                   // the fitted body
  std::string body_path, model_source;
  double mask_iou = 0, reproj_px = 0;
  bool show_image = true, show_mask = true, show_keypoints = true;
  float mask_alpha = 0.45f;
  std::vector<float> keypoint_lines_world;  // skeleton between the keypoints (2 vertices per line; photo inputs)
  int selected_keypoint = -1;               // index into keypoints_px drawn highlighted (-1: none)
  unsigned long version = 0;  // incremented when a session is opened or a photo loaded (everything re-uploads)
  unsigned long mask_version = 0, keypoints_version = 0;  // only the mask / the keypoints changed
};

// The binary mask the UI edits (rows top to bottom, 0/1).
using MaskImage = Mask;

enum class MaskTool : int { Box = 0, Foreground = 1, Background = 2 };

// The fit's inputs as the user edits them (ui/photo.cpp): the photo (file, folder entry or video
// frame), the cloth mask (import, GrabCut, strokes, undo) and the keypoints (import, drag, undo).
// Shown through s.session's image/mask/keypoint fields; start_fit uses the current mask/keypoints.
struct PhotoInputs {
  // photo
  bool attempted = false;          // the Input/Mask/Keypoints steps load the inputs once, lazily
  std::string source;              // what was chosen: an image, an image folder or a video
  std::string image_file;          // the image file shown (the folder's entry; the video itself)
  std::vector<std::string> folder; // image folder: its images (sorted)
  int frame = 0, frame_count = 1;  // folder index or video frame, and how many there are
  bool is_video = false;
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;        // width*height*3
  std::string error;               // last photo error (shown in the Input panel)
  // mask
  MaskImage mask;                  // the current cloth mask (empty: none)
  std::string mask_source;         // file it came from ("" = drawn / none)
  bool mask_edited = false;        // changed since it was imported (GrabCut, strokes)
  int mask_format = 0;             // pd::MaskFormat as int: 0 auto, 1 binary, 2 labels, 3 rgba
  std::vector<int> mask_classes = kClothingLabelIds;  // label-map ids that are cloth
  std::string mask_error;          // last mask error (shown in the Mask panel)
  std::deque<MaskImage> mask_undo; // previous masks, newest last (at most kMaskUndo)
  MaskTool tool = MaskTool::Box;
  int brush_px = 8;
  std::array<int, 4> box{0, 0, 0, 0};  // the box being dragged / last GrabCut box (image px)
  bool box_dragging = false, stroking = false;
  std::array<int, 2> stroke_last{0, 0};
  std::vector<std::array<int, 3>> strokes;  // x, y, foreground? of painted stroke points (GrabCut re-run)
  Snapshot<MaskImage> grabcut_result;  // before grabcut_job: outlives its thread
  unsigned long grabcut_seen = 0;
  bool grabcut_reported = true;
  Job grabcut_job;
  // keypoints
  std::vector<PersonKeypoints> people;  // all people of the imported file (edits go to `person`)
  int person = 0;
  std::string keypoints_source;
  bool keypoints_edited = false;
  std::string keypoints_error;
  std::deque<std::array<Keypoint, kBody25Count>> keypoint_undo;
  int dragging = -1;               // keypoint being dragged (-1: none)
  int selected = -1;               // last picked keypoint (panel: confidence 0 / re-place)
  bool placing = false;            // the next click places `selected`
  std::string save_mask_path, save_keypoints_path;  // panel fields
  unsigned long shown_session = 0; // s.session.version the overlays were last pushed into
  static constexpr size_t kMaskUndo = 8, kKeypointUndo = 32;
};

struct LogLine {
  LogLevel level;
  std::string text;
};

// Thread-safe ring of log lines (jobs log from worker threads).
class LogBuffer {
 public:
  void add(LogLevel level, const std::string& text);
  std::vector<LogLine> lines() const;
  LogLine last() const;
  size_t count() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  std::deque<LogLine> lines_;
  size_t total_ = 0;
};

struct AppState {
  // ---- persisted (ui_state.json)
  int window_width = 1440, window_height = 900;
  std::string body_path;  // empty: the default body (assets/body/default.npz)
  BodyParams params;      // pose (axis-angle), betas, translation: the canonical values
  std::string preset = "t-pose";  // last preset applied
  ViewOptions view;
  render::OrbitCamera camera;
  int current_step = 6;  // index into workflow_steps(); 6 = "Pose & Shape"
  bool log_open = false;

  // ---- runtime
  std::array<float, 72> pose_euler_deg{};  // what the pose sliders show: XYZ Euler angles per joint
  std::shared_ptr<const Body> body;
  std::string loaded_body_path;  // path `body` was loaded from
  Snapshot<std::shared_ptr<const Body>> body_slot;  // declared before body_job: outlives its thread
  Job body_job;                  // loads a body file off the UI thread
  bool body_job_reported = true;  // the last load's end was handled
  unsigned long body_generation = 0;
  bool pose_dirty = true;   // params changed: re-pose the body
  bool frame_camera = true; // place the camera around the body on the next frame
  PosedBody posed;
  unsigned long pose_version = 0;  // incremented whenever `posed` changes
  std::vector<float> drape_points;  // 8192*3 of the posed body
  std::vector<int> drape_parts;     // 8192 part labels
  std::map<std::string, StepState> steps;
  std::string modal_title, modal_message;  // shown in the error modal when non-empty
  LogBuffer log;
  float turntable_deg_per_s = 0.0f;  // > 0: the camera orbits continuously (View panel, bench)
  float frame_ms = 0.0f;  // smoothed wall time per frame
  float frame_ms_shown = 0.0f;       // the figure on screen, refreshed twice a second (an unchanged
  double frame_ms_shown_at = -1.0;   // frame is not redrawn; a figure changing every frame would defeat that)
  std::string gl_renderer;
  bool quit = false;
  bool show_about = false, show_help = false, show_open_body = false;
  std::string save_view_path;  // set by an action: the viewport writes itself there next frame
  struct RenderRequest { std::string path; int width = 0, height = 0; };
  RenderRequest render_request;  // offscreen render of the current view at a given size
  std::string state_file;  // where persisted state goes ("" = do not persist)
  OutfitState outfit;       // Outfit step (code persisted)
  DatasetBrowser dataset;   // Dataset step (folder persisted)
  SessionView session;      // --session DIR
  FitRun fit;               // Input step: fit a photo
  PhotoInputs photo;        // Input/Mask/Keypoints: the photo, its mask and keypoints being edited
  DrapeWorker drape_worker; // declared last: its thread stops before the state above goes

  AppState() = default;
  AppState(const AppState&) = delete;
  AppState& operator=(const AppState&) = delete;
};

// Sets the error modal from an exception caught in `action`.
void report_error(AppState& s, const std::string& action, const std::string& what);

// Runs a UI action; any exception becomes the error modal (the session stays intact).
template <class F>
bool guarded(AppState& s, const std::string& action, F&& f) {
  try {
    f();
    return true;
  } catch (const std::exception& e) {
    report_error(s, action, e.what());
  } catch (...) {
    report_error(s, action, "unknown error");
  }
  return false;
}

// Pose sliders <-> axis-angle. Euler XYZ in degrees, R = Rx(a) Ry(b) Rz(c), parent frame.
std::array<float, 3> axis_angle_to_euler_deg(const std::array<float, 3>& aa);
std::array<float, 3> euler_deg_to_axis_angle(const std::array<float, 3>& euler);
void sync_euler_from_params(AppState& s);         // after params.pose changed (preset, load)
void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg);

// Applies a named preset (pd::pose_preset) to the pose; keeps betas.
void apply_preset(AppState& s, const std::string& name);
void reset_pose(AppState& s);

// Starts loading `path` ("" = default body) on a worker thread; the UI picks it up.
void request_body(AppState& s, const std::string& path);
// Takes a finished body load, if any; re-poses when needed. Call once per frame.
void update_body(AppState& s);

// ---- Outfit step (ui/outfit.cpp). The outfit is re-draped on the DrapeWorker whenever
// the code or the posed body changed (latest request wins).
void set_outfit_code(AppState& s, std::vector<float> code);  // marks it for a re-drape
void random_outfit(AppState& s);             // Draper::random_code(seed), seed incremented
void select_training_outfit(AppState& s, int index);  // a training outfit's GLO code
void reset_outfit(AppState& s);              // all code numbers 0
// Loads another draping model ("" = shipped) for the current body on the worker.
void request_outfit_model(AppState& s, const std::string& model_path);
// Once per frame: takes model/drape results, posts a drape when the inputs changed.
void update_outfit(AppState& s);
// No model load or drape pending or running (frames mode waits for this before counting).
bool outfit_settled(const AppState& s);
// Length of the code after the network's projection into the unit ball, and before it.
float code_norm(const std::vector<float>& code);

// ---- Dataset step (ui/dataset.cpp). A folder that is not a dataset: returns false, the error
// (naming the folder/file) goes to s.dataset.error and the log/status line; the view is kept.
bool open_dataset(AppState& s, const std::string& folder);  // lists outfits, shows the saved outfit/pose (else 0, 0)
bool show_dataset_sample(AppState& s, int outfit, int pose); // sets the body's pose/shape from the sample
void close_dataset(AppState& s);

// ---- Fit session (ui/session.cpp): `pointdrape --session DIR`. Throws pd::Error for a bad folder
// (the state is left as it was); the outfit is then re-draped live from the session's code.
void open_session(AppState& s, const std::string& dir);

// ---- Fit (ui/fit.cpp): body fit, then outfit fit, on a worker; the body and the outfit cloud
// update live; at the end the session is saved and opened (open_session).
void start_fit(AppState& s);   // throws pd::Error when a fit is running or no body is loaded
void cancel_fit(AppState& s);
void update_fit(AppState& s);  // once per frame
bool fit_running(const AppState& s);

// ---- Photo inputs (ui/photo.cpp). Every function that can fail returns false and leaves the
// previous photo/mask/keypoints in place; the error (naming the file and the expectation) goes to
// s.photo.error / mask_error / keypoints_error and the log. Coordinates are image pixels.
bool load_photo(AppState& s, const std::string& path, int frame = 0);  // image, image folder or video
bool set_photo_frame(AppState& s, int frame);                          // folder entry / video frame
// The fit's inputs from s.fit (empty = the bundled sample): photo, mask, keypoints.
void load_photo_inputs(AppState& s);
bool import_mask(AppState& s, const std::string& path);  // with photo.mask_format / mask_classes
bool save_mask_file(AppState& s, const std::string& path);  // 0/255 PNG, atomic
void set_mask(AppState& s, MaskImage m);  // the previous mask goes onto the undo stack
bool undo_mask(AppState& s);
// GrabCut as a job: from `box` (x0, y0, x1, y1), or box all zero: re-run on the current mask
// with the painted strokes.
bool start_grabcut(AppState& s, std::array<int, 4> box);
bool grabcut_running(const AppState& s);
void mask_stroke_begin(AppState& s, int x, int y, bool foreground);  // paints (brush_px), undoable
void mask_stroke_to(AppState& s, int x, int y);
void mask_stroke_end(AppState& s);
// Mouse on the image in the Mask step (the current tool): press, drag, release.
void mask_tool_press(AppState& s, float x, float y);
void mask_tool_drag(AppState& s, float x, float y);
void mask_tool_release(AppState& s, float x, float y);
bool import_keypoints(AppState& s, const std::string& path);  // picks the largest person
bool select_person(AppState& s, int index);
bool save_keypoints_file(AppState& s, const std::string& path);  // OpenPose JSON, all people, atomic
PersonKeypoints* current_person(AppState& s);  // nullptr when none imported
// Nearest keypoint (confidence > 0) within radius_px of (x, y), else -1.
int keypoint_at(const AppState& s, float x, float y, float radius_px);
// Mouse on the image in the Keypoints step: press picks (or places the selected missing one),
// drag moves, release ends the drag (one undo step).
void keypoint_press(AppState& s, float x, float y, float radius_px);
void keypoint_drag(AppState& s, float x, float y);
void keypoint_release(AppState& s);
void set_keypoint(AppState& s, int index, float x, float y, float confidence);  // undoable
bool undo_keypoints(AppState& s);
void update_photo(AppState& s);  // once per frame: lazy load, GrabCut results
bool is_photo_step(int step);    // Input, Mask or Keypoints
// BODY_25 skeleton edges (pairs of keypoint indices).
const std::vector<std::array<int, 2>>& body25_edges();

// Persisted state <-> JSON text. from_json ignores unknown keys and keeps
// defaults for missing or malformed ones (and says which in the log).
std::string state_to_json(const AppState& s);
void state_from_json(AppState& s, const std::string& json_text);
void save_state(const AppState& s);  // atomic; no-op when s.state_file is empty
void load_state(AppState& s);        // missing file: defaults; bad file: defaults + warning

std::string default_state_file();  // pd::state_dir()/ui_state.json

}  // namespace pd::ui

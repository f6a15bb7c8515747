// The fit session folder, file by file (what the fields of session.json mean is the fit's:
// core/fit/fit_session.h):
//   session.json           the document: "format": "pointdrape-fit-session", "version": 2, and
//                          "files": the manifest, {name: {"bytes", "crc32"}} of every other file
//   outfit.ply             the outfit points (world frame, metres), coloured by visibility
//   keypoints.json         the person fitted, crop pixels (OpenPose JSON)
//   overlay.png            the crop with the fitted body and visible points (written, not read)
//   edited_mask.png        the cloth mask when it was edited in the app (0/255, image pixels)
//   edited_keypoints.json  the keypoints when they were edited in the app (image pixels)
//   video.json             a video's fit, every frame (fit-video; core/fit/video_fit.h)
// A save writes a staging folder beside the session and swaps it in whole (the old session stays
// as it was when the save fails partway); session.json is written last and names every file.
// Version 1 sessions (no manifest) are still read.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"

namespace pd {

constexpr const char* kSessionFormat = "pointdrape-fit-session";
constexpr int kSessionVersion = 2;  // the version written; 1 and 2 are read
constexpr const char* kSessionPoints = "outfit.ply";
constexpr const char* kSessionEditedMask = "edited_mask.png";
constexpr const char* kSessionEditedKeypoints = "edited_keypoints.json";
constexpr const char* kSessionVideo = "video.json";
// What session.json's "sources" records for an input edited in the app.
constexpr const char* kEditedInApp = "edited in the app";

// Where one input of a fit came from: a file, or the app (held in memory until the session
// saves it into its folder).
struct InputSource {
  std::string path;     // the file it was read from ("" = none, or edited)
  bool edited = false;  // edited in the app
  bool given() const { return edited || !path.empty(); }
  std::string describe() const { return edited ? kEditedInApp : path; }  // session.json "sources" value
};
InputSource input_source_from(const std::string& described);  // the inverse of describe()

struct SessionFolder {
  nlohmann::json doc = nlohmann::json::object();  // session.json
  std::vector<float> points;                       // outfit.ply (N*3; written when not empty)
  std::vector<uint8_t> point_rgb;                  // N*3 colours of points, or empty
  PersonKeypoints keypoints;                       // keypoints.json
  bool has_keypoints = false;                      // read: keypoints.json exists (always written)
  ImageU8 overlay;                                 // overlay.png (written when not empty)
  Mask edited_mask;                                // edited_mask.png (written when not empty)
  std::vector<PersonKeypoints> edited_keypoints;   // edited_keypoints.json (written when not empty)
  nlohmann::json video;                            // video.json (written when not null; read when present)
};

// pd::Error naming `dir` unless a session can be saved there: a new path, an empty folder or a fit
// session folder (not a file, not a folder of other files) in a writable parent. Cheap: call it
// before the work whose result is saved.
void check_session_folder_target(const std::string& dir);
// Writes the folder's files into a staging folder beside `dir`, then swaps it in for `dir` in one
// step; files of the old folder that are not session files are kept. session.json ("version" set
// to kSessionVersion, "files" its manifest) is written last.
void write_session_folder(const std::string& dir, const SessionFolder& folder);
// Reads session.json (pd::Error naming it when unreadable, not a fit session, of another version,
// or when a file does not match its manifest), keypoints.json
// when present and the points the document's "outfit"."points" names. The edited inputs are
// not read: session.json's "inputs" names them like any input file.
SessionFolder read_session_folder(const std::string& dir);

}  // namespace pd

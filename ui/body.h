// The Body step (ui/body.cpp): the body model file, loaded on a worker thread; AppState holds
// the loaded body and the posed body every step shows.
#pragma once
#include <string>

namespace pd::ui {

struct AppState;

// Starts loading `path` ("" = default body) on a worker thread; the UI picks it up.
void request_body(AppState& s, const std::string& path);
// Takes a finished body load, if any; re-poses when needed. Call once per frame.
void update_body(AppState& s);

}  // namespace pd::ui

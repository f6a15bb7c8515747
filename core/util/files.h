// Files and paths: atomic saving, whole-file reads, asset lookup.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

// Writes `bytes` to `path` atomically: a temporary file in the same folder,
// flushed, then renamed over `path`. Creates missing parent folders.
void write_file_atomic(const std::string& path, const std::string& bytes);
std::string read_file(const std::string& path);  // throws pd::Error naming the path

// Resolves a path inside assets/: $POINTDRAPE_ASSETS, then <exe>/../share/pointdrape/assets,
// then the install prefix, then the source tree. Returns the first that exists
// (or the source-tree path when none does, so errors name a sensible file).
std::string asset_path(const std::string& relative);
std::string assets_root();

// Per-user state folder (UI settings, recent files, autosaved session):
// $XDG_STATE_HOME/pointdrape or ~/.local/state/pointdrape. Created on demand.
std::string state_dir();

}  // namespace pd

// The Dataset step (ui/dataset.cpp): a garment dataset folder (core/garment/dataset_io.h), one
// outfit sample shown with the body posed from the sample's parameters.
#pragma once
#include <string>
#include <vector>

#include "core/garment/dataset_io.h"

namespace pd::ui {

struct AppState;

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

// A folder that is not a dataset: returns false, the error (naming the folder/file) goes to
// s.dataset.error and the log/status line; the view is kept.
bool open_dataset(AppState& s, const std::string& folder);  // lists outfits, shows the saved outfit/pose (else 0, 0)
bool show_dataset_sample(AppState& s, int outfit, int pose); // sets the body's pose/shape from the sample
void close_dataset(AppState& s);

}  // namespace pd::ui

// Dataset step logic (no ImGui): a garment dataset folder (core/garment/dataset_io.h), one
// outfit sample shown with the body posed from the sample's parameters.
#include "ui/dataset.h"

#include <algorithm>

#include "core/util/error.h"
#include "ui/app_state.h"

namespace pd::ui {
namespace {
void fail(AppState& s, const std::string& what) {
  s.dataset.error = what;
  log_error("dataset: ", what);
}
}  // namespace

bool open_dataset(AppState& s, const std::string& folder) {
  DatasetBrowser& d = s.dataset;
  try {
    if (folder.empty()) throw_error("dataset folder", "no folder given");
    const DatasetInfo info = read_dataset_info(folder);
    if (info.outfit_ids.empty()) throw_error(folder + "/dataset.json", "field 'outfits': the list is empty");
    std::vector<std::string> classes;
    for (const std::string& id : info.outfit_ids) classes.push_back(read_outfit(folder, id, false, false).garment_class);
    const bool same_folder = folder == d.folder;
    d.ids = info.outfit_ids;
    d.classes = std::move(classes);
    d.folder = folder;
    d.folder_input = folder;
    d.opened = true;
    d.data = OutfitData{};
    d.data_id.clear();
    d.error.clear();
    log_info("dataset ", folder, ": ", d.ids.size(), " outfits (", info.split, ", ", info.generator, ")");
    // Reopening the saved folder keeps the saved outfit/pose; another folder starts at the first sample.
    return show_dataset_sample(s, same_folder ? d.outfit : 0, same_folder ? d.pose : 0);
  } catch (const std::exception& e) {
    fail(s, e.what());
    return false;
  }
}

bool show_dataset_sample(AppState& s, int outfit, int pose) {
  DatasetBrowser& d = s.dataset;
  try {
    if (!d.opened || d.ids.empty()) throw_error("dataset", "no dataset folder is open");
    outfit = std::clamp(outfit, 0, static_cast<int>(d.ids.size()) - 1);
    if (d.data_id != d.ids[outfit]) {
      d.data = read_outfit(d.folder, d.ids[outfit], /*with_points=*/true, /*with_vertices=*/true);
      d.data_id = d.ids[outfit];
    }
    const int n = static_cast<int>(d.data.samples.size());
    if (n == 0) throw_error(d.folder + "/" + d.data_id, "the outfit has no pose samples");
    pose = std::clamp(pose, 0, n - 1);
    const PoseSampleData& p = d.data.samples[pose];
    const size_t nv = d.data.rest.vertices.size();
    if (p.vertices.size() != nv)
      throw_error(d.folder + "/" + d.data_id + "/samples.bin",
                  "sample " + std::to_string(pose) + " has " + std::to_string(p.vertices.size() / 3) +
                      " vertices, the rest mesh " + std::to_string(nv / 3));
    GarmentFrame f;
    f.outfit_id = d.data.id;
    f.garment_class = d.data.garment_class;
    f.params_json = d.data.params_json;
    f.rest_vertices = d.data.rest.vertices;
    f.faces = d.data.rest.faces;
    f.vertices = p.vertices;
    f.points = p.points;
    f.pose = p.pose;
    f.betas = p.betas;
    f.trans = p.trans;
    f.num_samples = n;
    d.frame = std::move(f);
    d.outfit = outfit;
    d.pose = pose;
    ++d.frame_version;
    d.error.clear();
    // The body takes the sample's parameters: the garment was simulated on exactly this body.
    s.params.pose = p.pose;
    s.params.betas = p.betas;
    s.params.trans = p.trans;
    s.preset.clear();
    sync_euler_from_params(s);
    s.pose_dirty = true;
    s.steps[Step::Dataset] = StepState::Done;
    return true;
  } catch (const std::exception& e) {
    fail(s, e.what());
    return false;
  }
}

void close_dataset(AppState& s) {
  DatasetBrowser& d = s.dataset;
  d.opened = false;
  d.ids.clear();
  d.classes.clear();
  d.data = OutfitData{};
  d.data_id.clear();
  d.frame = GarmentFrame{};
  ++d.frame_version;
  d.error.clear();
  s.steps[Step::Dataset] = StepState::NotStarted;
}

}  // namespace pd::ui

// The wardrobe: outfits kept as assets. A wardrobe is a folder with one subfolder per outfit:
//   <name>/outfit.json     {"version": 1, "name", "code": [d numbers], "class", "model_codes",
//                           "source", "created", "appearance": "appearance.pt" or absent}
//   <name>/thumbnail.png   the outfit's points drawn on the T-posed default body (front view)
//   <name>/appearance.pt   the captured appearance (optional, a copy)
// Each outfit is written into a staging folder and renamed into place (a crash leaves the old
// one or none, never half of one). Torch-free (ui/ uses it).
#pragma once
#include <string>
#include <vector>

#include "core/io/image.h"

namespace pd {

class Body;
class Draper;

struct WardrobeItem {
  std::string name;               // folder name: letters, digits, '-', '_', '.', spaces (no '/')
  std::vector<float> code;        // the outfit code (as fitted or edited; the network projects it)
  std::string outfit_class;       // nearest training class (nearest_outfit_class), "" when unknown
  std::string model_codes;        // outfit_codes_fingerprint() of the model the code belongs to
  std::string source;             // where it came from: a session folder, "designed", "blend ..."
  std::string created;            // UTC time, ISO 8601
  std::string appearance;         // file name inside the item folder, "" without one
  std::string folder;             // absolute item folder (set by list/load)
};

// Valid item name: 1-64 characters of [A-Za-z0-9 _.-], not starting with '.' (pd::Error otherwise).
void check_wardrobe_name(const std::string& name);

// Saves `item` (and `thumbnail` as thumbnail.png; `appearance_file`, when not empty, copied as
// appearance.pt) into wardrobe/<item.name>, replacing an outfit of that name. Returns the folder.
std::string save_wardrobe_item(const std::string& wardrobe, WardrobeItem item, const ImageU8& thumbnail,
                               const std::string& appearance_file = "");
// The outfits of a wardrobe, by name; a missing wardrobe folder is empty. A malformed item is
// skipped with a warning (one bad folder does not hide the others).
std::vector<WardrobeItem> list_wardrobe(const std::string& wardrobe);
WardrobeItem load_wardrobe_item(const std::string& item_folder);  // pd::Error naming the file
void remove_wardrobe_item(const std::string& wardrobe, const std::string& name);

// (1 - t) a + t b, projected into the unit ball (codes of the same model).
std::vector<float> blend_outfit_codes(const std::vector<float>& a, const std::vector<float>& b, double t);

// A top from one outfit with the bottom of another, on one posed body: the points of `top`
// (N*3) above the split height and those of `bottom` below it. The split height is the body's
// waist: the height of joint 3 (spine1) of the posed joints (24*3), measured along the body's
// up axis (pelvis -> neck). One-piece outfits are cut there too: a dress gives its bodice as
// the top and its skirt as the bottom.
std::vector<float> combine_top_and_bottom(const std::vector<float>& top, const std::vector<float>& bottom,
                                          const std::vector<float>& posed_joints);

// The outfit's points draped on `body` in its rest pose, over the shaded body, seen from the
// front: a size x size thumbnail.
ImageU8 wardrobe_thumbnail(const Body& body, const Draper& draper, const std::vector<float>& code, int size = 192);

// Saves `code` as outfit `name` in `wardrobe`: its class (nearest_outfit_class over the
// model's training codes), the fingerprint of those codes, and a thumbnail drawn with `draper`
// on `body`. The code must have the model's code_dim numbers. Returns the saved item.
WardrobeItem add_to_wardrobe(const std::string& wardrobe, const std::string& name, const std::vector<float>& code,
                             const Body& body, const Draper& draper, const std::string& source,
                             const std::string& appearance_file = "");

// The default wardrobe folder: $POINTDRAPE_WARDROBE, else $XDG_DATA_HOME/pointdrape/wardrobe,
// else ~/.local/share/pointdrape/wardrobe.
std::string default_wardrobe_path();

}  // namespace pd

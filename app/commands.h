// Subcommand registration for the `pointdrape` binary. Each cmd_*.cpp adds its
// subcommands; a subcommand's callback does the work by calling core/, render/
// or ui/ and returns normally or throws pd::Error (main prints it, exits 1).
#pragma once
#include <functional>

namespace CLI { class App; }

namespace pd::app {

struct Commands {
  CLI::App& root;   // `pointdrape ...`
  CLI::App& bench;  // `pointdrape bench ...`
};

void add_body_commands(Commands& c);     // make-body, body-info          (cmd_body.cpp)
void add_garment_commands(Commands& c);  // make-garments, check-data ... (cmd_garment.cpp)
void add_drape_commands(Commands& c);    // train-drape, eval-drape, make-sliders, eval-sliders, bench drape (cmd_drape.cpp)
void add_fit_commands(Commands& c);      // fit-body, fit, retarget, eval-geometry (cmd_fit.cpp)
void add_wardrobe_commands(Commands& c);    // wardrobe list / add / blend / remove (cmd_wardrobe.cpp)
void add_pose_commands(Commands& c);     // pose-sequence                 (cmd_pose.cpp)
void add_mocap_commands(Commands& c);    // convert-mocap, bench fit-stress (cmd_mocap.cpp)
void add_appearance_commands(Commands& c);  // capture-appearance, render-outfit, eval-appearance (cmd_appearance.cpp)
void add_export_commands(Commands& c);      // export (cmd_export.cpp)
void add_video_commands(Commands& c);       // fit-video, eval-video (cmd_video.cpp)
// GUI: options on the root (--screenshot, --frames, --session ...), `render`,
// `bench viewport`. Returns what runs when no subcommand is given.
std::function<int()> add_gui_commands(Commands& c);  // gui_main.cpp, or nogui_main.cpp when POINTDRAPE_GUI=OFF

}  // namespace pd::app

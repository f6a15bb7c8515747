// pointdrape: the GUI with no arguments; headless subcommands otherwise.
#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include <cstdio>

#include "app/commands.h"
#include "core/util/error_text.h"
#include "core/util/log.h"
#include "core/util/runtime.h"

int main(int argc, char** argv) {
  pd::configure_runtime(argc, argv);
  torch::set_num_threads(pd::runtime_threads());

  CLI::App root{"PointDrape: try outfits on avatars with point-based clothing models"};
  root.set_version_flag("--version", std::string("pointdrape ") + POINTDRAPE_VERSION_STRING);
  bool verbose = false;
  root.add_flag("-v,--verbose", verbose, "Print debug messages");
  // Subcommands run inside parse(), so the level must be set before it.
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "-v" || std::string(argv[i]) == "--verbose") pd::set_log_level(pd::LogLevel::Debug);
  }
  CLI::App* bench = root.add_subcommand("bench", "Speed benchmarks (figures for docs/BENCHMARKS.md)");
  bench->require_subcommand(1);
  pd::app::Commands cmds{root, *bench};
  pd::app::add_body_commands(cmds);
  pd::app::add_garment_commands(cmds);
  pd::app::add_drape_commands(cmds);
  pd::app::add_fit_commands(cmds);
  pd::app::add_wardrobe_commands(cmds);
  pd::app::add_pose_commands(cmds);
  pd::app::add_mocap_commands(cmds);
  pd::app::add_appearance_commands(cmds);
  pd::app::add_export_commands(cmds);
  pd::app::add_video_commands(cmds);
  std::function<int()> gui = pd::app::add_gui_commands(cmds);

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pointdrape: error: %s\n", pd::without_backtrace(e.what()).c_str());
    return 1;
  }
  try {
    if (root.get_subcommands().empty()) return gui();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pointdrape: error: %s\n", pd::without_backtrace(e.what()).c_str());
    return 1;
  }
  return 0;
}

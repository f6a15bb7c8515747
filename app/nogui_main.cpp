// Built when POINTDRAPE_GUI=OFF: the training path has no viewport.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "app/commands.h"

namespace pd::app {

std::function<int()> add_gui_commands(Commands&) {
  return [] {
    std::fprintf(stderr, "pointdrape: built without the GUI (POINTDRAPE_GUI=OFF); run a subcommand, see --help\n");
    return 2;
  };
}

}  // namespace pd::app

// The GUI entry point, `render` and `bench viewport`.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "app/commands.h"

namespace pd::app {

std::function<int()> add_gui_commands(Commands&) {
  return [] {
    std::fprintf(stderr, "pointdrape: GUI not written yet\n");
    return 2;
  };
}

}  // namespace pd::app

// Subcommands of the neural appearance: capture-appearance, render-outfit,
// eval-appearance; bench neural-render.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"

namespace pd::app {

void add_appearance_commands(Commands& c) {
  (void)c;
}

}  // namespace pd::app

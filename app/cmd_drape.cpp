// Subcommands: train-drape,eval-drape.
#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace pd::app {

void add_drape_commands(Commands& c) { (void)c; }

}  // namespace pd::app

// Subcommands: fit-body,fit,retarget,eval-geometry.
#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace pd::app {

void add_fit_commands(Commands& c) { (void)c; }

}  // namespace pd::app

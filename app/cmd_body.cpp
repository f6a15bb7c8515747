// Subcommands: make-body,body-info.
#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace pd::app {

void add_body_commands(Commands& c) { (void)c; }

}  // namespace pd::app

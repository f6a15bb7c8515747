// Subcommands: make-garments,check-data,import-cloth3d.
#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace pd::app {

void add_garment_commands(Commands& c) { (void)c; }

}  // namespace pd::app

// Subcommands of the neural appearance: capture-appearance, render-outfit,
// eval-appearance; bench neural-render.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/eval/neural_render_bench.h"

namespace pd::app {

void add_appearance_commands(Commands& c) {
  {
    auto o = std::make_shared<NeuralRenderBenchOptions>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand("neural-render",
                                         "Appearance renderer time at 256 and 512 px: shipped vs paper renderer, raster share");
    s->add_option("--repeats", o->repeats, "Timed frames per renderer and size")->capture_default_str();
    s->add_option("--warmup", o->warmup, "Untimed frames first")->capture_default_str();
    s->add_option("--config", o->shipped_config, "Shipped renderer config (default assets/configs/renderer_fast.json)");
    s->add_option("--paper-config", o->paper_config, "Paper renderer config (default assets/configs/renderer_paper.json)");
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json] {
      nlohmann::json j = bench_neural_render(*o);
      std::printf("%s\n", *json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
}

}  // namespace pd::app

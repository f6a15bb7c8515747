// Subcommands: wardrobe list | add | blend | remove (the outfits kept as assets: core/fit/wardrobe.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/body/body.h"
#include "core/drape/drape.h"
#include "core/fit/fit_session.h"
#include "core/fit/wardrobe.h"
#include "core/util/error.h"

namespace pd::app {

namespace {

nlohmann::json item_json(const WardrobeItem& it) {
  return {{"name", it.name},       {"class", it.outfit_class}, {"code", it.code},
          {"source", it.source},   {"created", it.created},    {"appearance", !it.appearance.empty()},
          {"folder", it.folder}};
}

struct WardrobeOpts {
  std::string wardrobe, model, body;
};

void add_common(CLI::App* s, WardrobeOpts& o) {
  s->add_option("--wardrobe", o.wardrobe, "Wardrobe folder (default: $POINTDRAPE_WARDROBE or ~/.local/share/pointdrape/wardrobe)");
}

std::string wardrobe_of(const WardrobeOpts& o) { return o.wardrobe.empty() ? default_wardrobe_path() : o.wardrobe; }

}  // namespace

void add_wardrobe_commands(Commands& c) {
  CLI::App* w = c.root.add_subcommand("wardrobe", "Outfits kept as assets: list, add, blend, remove");
  w->require_subcommand(1);
  {
    auto o = std::make_shared<WardrobeOpts>();
    CLI::App* s = w->add_subcommand("list", "The wardrobe's outfits as JSON");
    add_common(s, *o);
    s->callback([o] {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& it : list_wardrobe(wardrobe_of(*o))) j.push_back(item_json(it));
      std::printf("%s\n", j.dump(2).c_str());
    });
  }
  {
    struct Opts : WardrobeOpts {
      std::string name, session, appearance;
      std::vector<float> code;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = w->add_subcommand("add", "Keep a fitted session's outfit (or a code) in the wardrobe");
    add_common(s, *o);
    s->add_option("--name", o->name, "Outfit name")->required();
    auto* src = s->add_option("--session", o->session, "Fit session folder whose outfit code to keep");
    s->add_option("--code", o->code, "Or the outfit code itself (code_dim numbers)")->delimiter(',')->excludes(src);
    s->add_option("--appearance", o->appearance, "Captured appearance file to keep with it");
    s->add_option("--model", o->model, "Draping model (default: the shipped one)");
    s->add_option("--body", o->body, "Body model (default: the bundled body)");
    s->callback([o] {
      if (o->session.empty() && o->code.empty()) throw_error("wardrobe add", "give --session or --code");
      std::vector<float> code = o->code;
      std::string source = "designed";
      if (!o->session.empty()) {
        const FitSession fs = load_session(o->session);
        if (fs.code.empty()) throw_error(o->session, "the session has no fitted outfit code");
        code = fs.code;
        source = o->session;
      }
      const std::string body_path = o->body.empty() ? default_body_path() : o->body;
      Body body(body_path);
      Draper draper;
      draper.load(o->model, body_path);
      const WardrobeItem it = add_to_wardrobe(wardrobe_of(*o), o->name, code, body, draper, source, o->appearance);
      std::printf("%s\n", item_json(it).dump(2).c_str());
    });
  }
  {
    struct Opts : WardrobeOpts {
      std::string a, b, name;
      double t = 0.5;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = w->add_subcommand("blend", "Keep the blend (1-t) A + t B of two wardrobe outfits as a new one");
    add_common(s, *o);
    s->add_option("--a", o->a, "First outfit's name")->required();
    s->add_option("--b", o->b, "Second outfit's name")->required();
    s->add_option("--t", o->t, "Blend weight of B (0 = A, 1 = B)")->capture_default_str();
    s->add_option("--name", o->name, "Name of the blend")->required();
    s->add_option("--model", o->model, "Draping model (default: the shipped one)");
    s->add_option("--body", o->body, "Body model (default: the bundled body)");
    s->callback([o] {
      const std::string dir = wardrobe_of(*o);
      check_wardrobe_name(o->a);
      check_wardrobe_name(o->b);
      const WardrobeItem a = load_wardrobe_item(dir + "/" + o->a), b = load_wardrobe_item(dir + "/" + o->b);
      if (!a.model_codes.empty() && !b.model_codes.empty() && a.model_codes != b.model_codes)
        throw_error("wardrobe blend", "'" + o->a + "' and '" + o->b + "' belong to different draping models");
      const std::string body_path = o->body.empty() ? default_body_path() : o->body;
      Body body(body_path);
      Draper draper;
      draper.load(o->model, body_path);
      char src[128];
      std::snprintf(src, sizeof src, "blend %.3f", o->t);
      const WardrobeItem it = add_to_wardrobe(dir, o->name, blend_outfit_codes(a.code, b.code, o->t), body, draper,
                                              std::string(src) + " of '" + o->a + "' and '" + o->b + "'");
      std::printf("%s\n", item_json(it).dump(2).c_str());
    });
  }
  {
    struct Opts : WardrobeOpts {
      std::string name;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = w->add_subcommand("remove", "Remove an outfit from the wardrobe");
    add_common(s, *o);
    s->add_option("--name", o->name, "Outfit name")->required();
    s->callback([o] { remove_wardrobe_item(wardrobe_of(*o), o->name); });
  }
}

}  // namespace pd::app

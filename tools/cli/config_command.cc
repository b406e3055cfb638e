#include "config_command.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "monotag/core/errors.h"
#include "monotag/run/run_config.h"

namespace monotag::cli {
namespace {

struct ConfigArgs {
  bool list = false;
  bool json = false;
};

void PrintOptions(const ConfigArgs& args) {
  if (!args.list) throw ConfigError("config: nothing to do (use --list)");
  const std::vector<OptionInfo> rows = ListRunOptions();
  if (args.json) {
    nlohmann::json json = nlohmann::json::array();
    for (const OptionInfo& r : rows)
      json.push_back({{"key", r.key}, {"default", r.default_value}, {"unit", r.unit}, {"range", r.range},
                      {"meaning", r.meaning}});
    std::printf("%s\n", json.dump(2).c_str());
    return;
  }
  size_t key_width = 0, default_width = 0;
  for (const OptionInfo& r : rows) {
    key_width = std::max(key_width, r.key.size());
    default_width = std::max(default_width, r.default_value.dump().size());
  }
  std::printf("%-*s  %-*s  %-12s %-14s %s\n", static_cast<int>(key_width), "key", static_cast<int>(default_width),
              "default", "unit", "range", "meaning");
  for (const OptionInfo& r : rows)
    std::printf("%-*s  %-*s  %-12s %-14s %s\n", static_cast<int>(key_width), r.key.c_str(),
                static_cast<int>(default_width), r.default_value.dump().c_str(), r.unit.c_str(), r.range.c_str(),
                r.meaning.c_str());
  std::printf("\nSet any key with --set key=value or a profile (--config, schema monotag.config/1).\n");
}

}  // namespace

void AddConfigCommand(CLI::App* app) {
  auto args = std::make_shared<ConfigArgs>();
  CLI::App* cmd = app->add_subcommand("config", "Describe the configuration of `monotag run`");
  cmd->add_flag("--list", args->list, "Print every key with its default, unit, range and meaning");
  cmd->add_flag("--json", args->json, "With --list: as a JSON array");
  cmd->callback([args] { PrintOptions(*args); });
}

}  // namespace monotag::cli

// vrl config: prints the resolved configuration, every key with its value.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "vrl/experiment/config.h"

namespace vrl::cli {

void add_config_command(CLI::App& app, std::vector<Command>& out) {
  struct Args {
    std::string config;
    std::vector<std::string> sets;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("config", "print the resolved configuration as TOML");
  cmd->add_option("--config", a->config, "TOML config file")->check(input_file("config file"));
  cmd->add_option("--set", a->sets, "override one setting, key=value (repeatable)");
  out.push_back({cmd, [a] {
                   const auto c = experiment::load_config(a->config, a->sets);
                   std::fputs(experiment::to_toml(c).c_str(), stdout);
                   return 0;
                 }});
}

}  // namespace vrl::cli

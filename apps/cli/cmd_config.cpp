// vrl config: prints the resolved configuration, every key with its value.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "vrl/experiment/config.h"
#include "vrl/plugin/hardware_plugin.h"

namespace vrl::cli {

void add_config_command(CLI::App& app, std::vector<Command>& out) {
  struct Args {
    std::string config;
    std::vector<std::string> sets;
    std::string hardware_plugin;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("config", "print the resolved configuration as TOML");
  cmd->add_option("--config", a->config, "TOML config file")->check(input_file("config file"));
  cmd->add_option("--set", a->sets, "override one setting, key=value (repeatable)");
  cmd->add_option("--hardware-plugin", a->hardware_plugin,
                  "a lab's hardware plugin (.so): its own settings appear as [plugin], each with its unit, range and meaning");
  out.push_back({cmd, [a] {
                   std::unique_ptr<plugin::HardwarePlugin> hardware;
                   if (!a->hardware_plugin.empty()) hardware = std::make_unique<plugin::HardwarePlugin>(a->hardware_plugin);
                   const auto c = experiment::load_config(
                       a->config, a->sets, hardware ? hardware->settings() : std::vector<experiment::PluginSetting>{});
                   std::fputs(experiment::to_toml(c).c_str(), stdout);
                   // what each of the plugin's own settings means, as TOML comments
                   if (hardware && !c.plugin.empty()) {
                     std::printf("\n# [plugin]: the settings of hardware plugin '%s'\n", hardware->name().c_str());
                     for (const auto& p : c.plugin) {
                       std::printf("#   plugin.%s: %s, in [%g, %g]%s%s\n", p.key.c_str(), p.unit.c_str(), p.min, p.max,
                                   p.doc.empty() ? "" : "; ", p.doc.c_str());
                     }
                   }
                   return 0;
                 }});
}

}  // namespace vrl::cli

// vrl keygen: a CURVE key pair for a node or a client (docs/protocol.md, "Security").

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "vrl/net/transport.h"

namespace vrl::cli {

void add_keygen_command(CLI::App& app, std::vector<Command>& out) {
  struct Args {
    std::string name;
    std::string dir = ".";
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("keygen", "make a CURVE key pair: NAME.key (secret, keep it) and NAME.pub");
  cmd->add_option("name", a->name, "file name stem, e.g. robot or learner")->required();
  cmd->add_option("--dir", a->dir, "folder for the two files");
  out.push_back({cmd, [a] {
                   const auto k = net::generate_keypair();
                   net::write_keypair(k, a->dir, a->name);
                   std::printf("wrote %s/%s.key (secret) and %s/%s.pub; public key %s\n", a->dir.c_str(),
                               a->name.c_str(), a->dir.c_str(), a->name.c_str(), k.public_key.c_str());
                   return 0;
                 }});
}

}  // namespace vrl::cli

#pragma once
// The `arkiosk` command: option parsing, configuration, and the subcommands.
namespace arkiosk::app {

// Exit codes: 0 ok, 1 failed, 2 usage (bad option, bad configuration).
int run_cli(int argc, char** argv);

}  // namespace arkiosk::app

// Pipeline role: the front door of synthesis: backlot-synth's subcommands (sample, analyze,
// run, export, compare, ...) each drive one or more stages.
// Subcommands of backlot-synth register themselves here, one file each
// (cmd_info.cpp, cmd_sample.cpp, ...), so that modules add commands without
// touching main.cpp.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace synth::cmd {

/// Add the options of one subcommand to `sub` and return the function that runs
/// it once parsed. It returns an exit code and may throw synth::Error.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub)>;

struct CommandInfo {
    std::string name;
    std::string description;
    int order;  ///< position in --help
    CommandSetup setup;
};

std::vector<CommandInfo>& command_registry();

struct RegisterCommand {
    RegisterCommand(CommandInfo info) { command_registry().push_back(std::move(info)); }
};

}  // namespace synth::cmd

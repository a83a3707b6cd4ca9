// backlot-synth: thin driver. Parses the command line, runs one subcommand,
// maps synth::Error to the contract's exit codes.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>

#include "base/error.h"
#include "base/file_util.h"
#include "base/log.h"
#include "base/parallel.h"
#include "base/version.h"
#include "cmd/command.h"

using namespace synth;

namespace synth::cmd {
std::vector<CommandInfo>& command_registry() {
    static std::vector<CommandInfo> registry;
    return registry;
}
}  // namespace synth::cmd

int main(int argc, char** argv) {
    CLI::App app{"backlot-synth: motion analysis and synthesis of background scenes"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("backlot-synth ") + BACKLOT_VERSION);
    int threads = 0;
    bool quiet = false, verbose = false;
    app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    app.add_flag("-q,--quiet", quiet, "only errors on stderr");
    app.add_flag("-v,--verbose", verbose, "debug output on stderr");

    auto& registry = cmd::command_registry();
    std::sort(registry.begin(), registry.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
    std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
    for (auto& info : registry) {
        CLI::App* sub = app.add_subcommand(info.name, info.description);
        runners.emplace_back(sub, info.setup(*sub));
    }

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        int rc = app.exit(e);
        return rc == 0 ? 0 : static_cast<int>(Exit::usage);
    }

    set_log_level(quiet ? LogLevel::quiet : verbose ? LogLevel::debug : LogLevel::info);
    set_thread_count(threads);
    install_signal_cleanup();
    return run_reporting_errors([&] {
        for (auto& [sub, run] : runners)
            if (sub->parsed()) return run();
        return static_cast<int>(Exit::usage);
    });
}

#pragma once
// Internal to the campaign command line: what every `deflect campaign ...` subcommand file shares.
#include <CLI/CLI.hpp>

#include <functional>

namespace deflect::campaign::cli_support {

/// Runs `body`; bad input (a refused config or argument) exits 2 with its message, anything else 1.
void reporting_errors(const std::function<void()>& body);

/// The `deflect campaign` subcommand group, created by whichever file registers first.
CLI::App* campaign_group(CLI::App& app);

}  // namespace deflect::campaign::cli_support

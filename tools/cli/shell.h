#pragma once
// What bench, batch and report share: shell quoting, logged commands, manifest paths.

#include <filesystem>
#include <string>

namespace monotag::cli {

// One shell word: single quotes, an embedded quote closed, escaped and reopened.
std::string ShellQuote(const std::string& text);

// Runs `command` with its output into `log`; the exit code, or -1 when it did not exit.
int RunLogged(const std::string& command, const std::filesystem::path& log);

// The last line of a log ("" when it cannot be read): what a failure message quotes.
std::string LastLine(const std::filesystem::path& log);

// A path a manifest or suite names, taken relative to the folder `base` it lies in
// (absolute and empty paths as they are).
std::string ResolveAgainst(const std::filesystem::path& base, const std::string& path);

// This executable, to run its own subcommands.
std::string SelfExecutable();

}  // namespace monotag::cli

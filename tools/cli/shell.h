#pragma once
// Commands the CLI runs through the shell (bench, batch, report): quoting and logs.

#include <filesystem>
#include <string>

namespace monotag::cli {

// One shell word: single quotes, an embedded quote closed, escaped and reopened.
std::string ShellQuote(const std::string& text);

// Runs `command` with its output into `log`; the exit code, or -1 when it did not exit.
int RunLogged(const std::string& command, const std::filesystem::path& log);

// The last line of a log ("" when it cannot be read): what a failure message quotes.
std::string LastLine(const std::filesystem::path& log);

// This executable, to run its own subcommands.
std::string SelfExecutable();

}  // namespace monotag::cli

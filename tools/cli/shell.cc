#include "shell.h"

#include <sys/wait.h>

#include <cstdlib>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag::cli {

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

int RunLogged(const std::string& command, const std::filesystem::path& log) {
  const int status = std::system((command + " > " + ShellQuote(log.string()) + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string LastLine(const std::filesystem::path& log) {
  std::string text;
  try {
    text = ReadTextFile(log.string());
  } catch (const Error&) {
    return "";
  }
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text.substr(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
}

std::string ResolveAgainst(const std::filesystem::path& base, const std::string& path) {
  return path.empty() || std::filesystem::path(path).is_absolute() ? path : (base / path).lexically_normal().string();
}

std::string SelfExecutable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

}  // namespace monotag::cli

#include "monotag/core/file_io.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "monotag/core/errors.h"

namespace monotag {
namespace fs = std::filesystem;

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read file '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void ForEachDataLine(const std::string& path, const std::function<void(const std::string&, int)>& visit) {
  std::istringstream in(ReadTextFile(path));
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    visit(line, line_number);
  }
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot write file '" + temp + "'");
    out << content;
    out.flush();
    if (!out) throw IoError("failed writing file '" + temp + "'");
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw IoError("cannot move '" + temp + "' to '" + path + "'");
  }
}

void PrepareOutputDirectory(const std::string& path, bool force) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    if (!fs::is_directory(path, ec)) throw IoError("output '" + path + "' exists and is a file");
    if (!fs::is_empty(path, ec)) {
      if (!force)
        throw IoError("output folder '" + path + "' exists and is not empty (use --force)");
      fs::remove_all(path, ec);
      if (ec) throw IoError("cannot remove '" + path + "': " + ec.message());
    }
  }
  fs::create_directories(path, ec);
  if (ec) throw IoError("cannot create folder '" + path + "': " + ec.message());
}

bool PathIsWithin(const std::string& inner, const std::string& outer) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path i = fs::weakly_canonical(fs::absolute(inner, ec), ec);
  const fs::path o = fs::weakly_canonical(fs::absolute(outer, ec), ec);
  auto a = i.begin();
  for (auto b = o.begin(); b != o.end(); ++b, ++a)
    if (a == i.end() || *a != *b) return false;
  return true;
}

}  // namespace monotag

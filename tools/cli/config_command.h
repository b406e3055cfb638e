#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag config --list`: every configuration key with its default, unit, range and meaning.
void AddConfigCommand(CLI::App* app);
}  // namespace monotag::cli

#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {
// `monotag eval`: ATE/RPE/coverage of an output folder or TUM file against a reference.
void AddEvalCommand(CLI::App* app);
}  // namespace monotag::cli

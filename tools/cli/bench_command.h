#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag bench SUITE.json --out DIR`: the regression benchmark runner (docs/evaluation.md).
void AddBenchCommand(CLI::App* app);

}  // namespace monotag::cli

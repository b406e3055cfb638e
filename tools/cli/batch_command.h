#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag batch MANIFEST --out DIR`: one `monotag run` per recording into DIR/runs/NAME,
// locally with GNU parallel or as a Slurm job array (--slurm), resumable (finished outputs
// are skipped), and a summary table of all of them (docs/batch.md).
void AddBatchCommand(CLI::App* app);

}  // namespace monotag::cli

#pragma once
// The `campaign` and `report` subcommands of the grainstate command line (docs/campaign.md):
//   grainstate campaign CAMPAIGN.toml --out DIR [--jobs J] [--threads T] [--quiet] [--dry-run]
//   mpirun -n R grainstate campaign CAMPAIGN.toml --out DIR [--threads T]
//   grainstate report DIR
// Exit codes: 0 every run done, 1 bad input (nothing written), 2 a run failed (the others completed).
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

namespace gs::campaign {

class Subcommands {
 public:
  explicit Subcommands(CLI::App& app);
  bool selected() const;  // after parsing: one of these subcommands was given
  int execute() const;    // runs it; returns the exit code

 private:
  int campaign() const;
  int report() const;
  CLI::App* campaign_;
  CLI::App* report_;
  std::string file_, out_, report_dir_;
  int jobs_ = 0, threads_ = 1;
  bool quiet_ = false, dry_run_ = false;
};

std::unique_ptr<Subcommands> add_subcommands(CLI::App& app);

bool built_with_mpi();  // campaigns can run across MPI ranks

}  // namespace gs::campaign

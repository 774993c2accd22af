// Sub-commands of the `coopnav` front end; each file registers one on the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace coopnav::cli {

/// `coopnav run SCENARIO`: one agent process per robot (+ fusion center), results, summary, plots.
void add_run_command(CLI::App& app);
/// `coopnav mc SCENARIO --runs M`: Monte Carlo in-process through the in-process Bus.
void add_mc_command(CLI::App& app);
/// `coopnav eval RUN_DIR`: metrics and plots recomputed from result files.
void add_eval_command(CLI::App& app);

/// Exit status of the command that ran (commands set it; main returns it).
int& exit_status();

}  // namespace coopnav::cli

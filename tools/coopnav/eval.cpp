// `coopnav eval RUN_DIR`: metrics recomputed from the result files of a run (agent_*/state.csv against
// agent_*/truth.tum), written into RUN_DIR/summary.json under "metrics", a table, and plots (Kia Fig. 4-like
// trajectories with 3-sigma ellipses, error and +-3 sigma over time). The work is coopnav_eval_run's.
#include <spdlog/spdlog.h>

#include <memory>

#include "commands.hpp"
#include "coopnav/eval_run/run_dir.hpp"

namespace coopnav::cli {

void add_eval_command(CLI::App& app) {
  struct Options {
    std::string dir;
    bool plots = true;
    double tolerance = 1e-6;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("eval", "metrics and plots of a run directory (agent_*/state.csv vs truth.tum)");
  cmd->add_option("run_dir", o->dir, "run directory written by `coopnav run`")->required()->check(CLI::ExistingDirectory);
  cmd->add_flag("!--no-plots", o->plots, "do not run tools/plot/plot_run.py");
  cmd->add_option("--time-tolerance", o->tolerance, "s: a state row matches the truth line within this")
      ->check(CLI::PositiveNumber);
  cmd->callback([o] {
    eval_run::EvalOptions eo;
    eo.time_tolerance = o->tolerance;
    eo.plots = o->plots;
    const auto metrics = eval_run::evaluate_run_dir(o->dir, eo);
    eval_run::print_table(metrics);
    spdlog::info("metrics written to {}/summary.json", o->dir);
  });
}

}  // namespace coopnav::cli

// coopnav: the front end. `coopnav run`, `coopnav mc`, `coopnav eval`; --help on each.
#include <spdlog/spdlog.h>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"coopnav: multi-robot cooperative localization (Kia et al. 2016) over Fast DDS"};
  app.require_subcommand(1);
  std::string level = "info";
  app.add_option("--log-level", level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  coopnav::cli::add_run_command(app);
  coopnav::cli::add_mc_command(app);
  coopnav::cli::add_eval_command(app);
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(level)); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return coopnav::cli::exit_status();
}

int& coopnav::cli::exit_status() {
  static int status = 0;
  return status;
}

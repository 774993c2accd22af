#include "coopnav/eval_run/plotting.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <mutex>

namespace coopnav::eval_run {

namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

bool imports_matplotlib(const std::string& interpreter) {
  const std::string cmd = shell_quote(interpreter) +
                          " -c 'import matplotlib; matplotlib.use(\"Agg\"); import matplotlib.pyplot, numpy'"
                          " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

std::optional<std::string> find_plot_interpreter() {
  static std::once_flag once;
  static std::optional<std::string> found;
  std::call_once(once, [] {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("COOPNAV_PYTHON"); env && *env) candidates.emplace_back(env);
    candidates.emplace_back("/usr/bin/python3");
    candidates.emplace_back("python3");
    for (const auto& c : candidates) {
      if (imports_matplotlib(c)) {
        found = c;
        return;
      }
    }
  });
  return found;
}

std::filesystem::path plot_script_dir() {
  if (const char* env = std::getenv("COOPNAV_PLOT_DIR"); env && *env) return env;
  return COOPNAV_PLOT_SCRIPT_DIR;
}

bool run_plot_script(const std::string& script, const std::vector<std::string>& args) {
  const auto path = plot_script_dir() / script;
  if (!std::filesystem::exists(path)) {
    spdlog::warn("plots skipped: {} not found (set COOPNAV_PLOT_DIR)", path.string());
    return false;
  }
  const auto interpreter = find_plot_interpreter();
  if (!interpreter) {
    spdlog::warn("plots skipped: no Python with matplotlib and numpy (tried $COOPNAV_PYTHON, /usr/bin/python3, "
                 "python3; on Debian: apt-get install python3-matplotlib)");
    return false;
  }
  std::string cmd = "MPLBACKEND=Agg " + shell_quote(*interpreter) + " " + shell_quote(path.string());
  for (const auto& a : args) cmd += " " + shell_quote(a);
  spdlog::debug("plotting: {}", cmd);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    spdlog::warn("plots incomplete: {} exited with status {}", script, rc);
    return false;
  }
  return true;
}

}  // namespace coopnav::eval_run

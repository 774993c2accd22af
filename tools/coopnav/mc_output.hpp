// What the planar (mc.cpp) and the VIO (vio.cpp) Monte Carlo write alike: UTC time stamps for the default output
// directory and the metadata, the build type, and the plot step (run a tools/plot script, list its PNGs in summary.json).
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "coopnav/eval_run/plotting.hpp"
#include "coopnav/io/results.hpp"

namespace coopnav::cli {

/// summary.json metadata "optimized_build": timings of a build with assertions mean little.
#ifdef NDEBUG
inline constexpr bool kOptimizedBuild = true;
#else
inline constexpr bool kOptimizedBuild = false;
#endif

/// The current UTC time through strftime(format).
inline std::string utc_stamp(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

/// Runs tools/plot/<script> on out; if it succeeds, lists the PNG files of out (sorted) as summary["plots"] and
/// rewrites out/summary.json. Plotting never fails the command (eval_run::run_plot_script warns instead).
inline void plot_and_list(const std::filesystem::path& out, const char* script, nlohmann::json& summary) {
  if (!eval_run::run_plot_script(script, {out.string()})) return;
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(out))
    if (e.path().extension() == ".png") names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  summary["plots"] = names;
  io::write_json_atomic(out / "summary.json", summary);
}

}  // namespace coopnav::cli

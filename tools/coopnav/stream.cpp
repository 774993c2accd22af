// Recorded OpenVINS streams (datasets/openvins_stream.hpp) through the front end (issue 16):
//   `coopnav run --dataset STREAM`: coopnav's MSCKF on the stream in this process (one robot: the "msckf" node under
//       the team runner, as `coopnav mc` runs it; no DDS team to form), its result files, and the comparison with
//       the OpenVINS estimate recorded in the stream;
//   `coopnav mc --dataset DIR ...`: the same for every stream of the directories (a stream, or a folder of streams),
//       one after the other (so the time per frame is not shared with a parallel run), the table with OpenVINS beside
//       coopnav per stream and the means per trajectory (the stream name without its _s<seed> suffix).
// Every figure is computed by vio_sim::evaluate_trajectory from the two estimate files: coopnav's RUN/agent_1/
// state.csv, read back, and the stream's openvins_estimate.csv.
//
// RUN/ (one stream):  agent_1/{estimate.tum, truth.tum, state.csv, vio.csv}, errors.csv (per frame, both estimators:
// t, e_theta (rad, IMU frame), sigma_theta, e_p (m), sigma_p, NEES, yaw and tilt error in deg), summary.json, stream_errors.png
// (tools/plot/plot_stream.py: both filters' errors with +-3 sigma and NEES against time).
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>

#include "commands.hpp"
#include "coopnav/datasets/openvins_stream.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/recorded_stream.hpp"
#include "mc_output.hpp"

namespace coopnav::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using vio_sim::TrajectoryEvaluation;

constexpr int kRobot = 1;

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(f >> a >> b >> c)) return "unknown";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", a, b, c);
  return buf;
}

nlohmann::json metrics_json(const TrajectoryEvaluation& e) {
  return {{"frames", e.frames.size()},
          {"ori_rmse_deg", e.rmse_ori_deg},
          {"pos_rmse_m", e.rmse_pos_m},
          {"yaw_rmse_deg", e.rmse_yaw_deg},
          {"tilt_rmse_deg", e.rmse_tilt_deg},
          {"anees_ori", e.anees_ori},
          {"anees_pos", e.anees_pos},
          {"anees_bounds", {e.bounds.lower, e.bounds.upper}},
          {"anees_ori_inside", e.bounds.contains(e.anees_ori)},
          {"anees_pos_inside", e.bounds.contains(e.anees_pos)}};
}

/// A status line on stderr while a stream runs (every 0.2 s on a terminal, every 10 s otherwise).
class FrameStatus {
public:
  FrameStatus(std::string name, std::size_t total) : name_(std::move(name)), total_(total), tty_(::isatty(2) == 1) {}
  void frame(std::size_t k) {
    const auto now = Clock::now();
    if (k != total_ && now - last_ < std::chrono::milliseconds(tty_ ? 200 : 10000)) return;
    last_ = now;
    std::fprintf(stderr, "%s%s: frame %zu / %zu%s", tty_ ? "\r" : "", name_.c_str(), k, total_, tty_ ? "   " : "\n");
    if (tty_ && k == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

private:
  std::string name_;
  std::size_t total_;
  bool tty_;
  Clock::time_point last_ = Clock::now();
};

void write_errors_csv(const fs::path& path, const TrajectoryEvaluation& coopnav, const TrajectoryEvaluation* openvins) {
  io::LineFile f(path);
  std::string header = "t";
  for (const char* who : {"coopnav", "openvins"}) {
    if (std::string(who) == "openvins" && !openvins) break;
    for (const char* q : {"eth", "sth"})
      for (const char* a : {"x", "y", "z"}) header += std::string(",") + who + "_" + q + a;
    for (const char* q : {"ep", "sp"})
      for (const char* a : {"x", "y", "z"}) header += std::string(",") + who + "_" + q + a;
    header += std::string(",") + who + "_nees_ori," + who + "_nees_pos," + who + "_yaw_deg," + who + "_tilt_deg";
  }
  f.write_line(header);
  std::map<double, const vio_sim::FrameError*> ov;
  if (openvins)
    for (const auto& e : openvins->frames) ov[e.t] = &e;
  const auto cols = [](const vio_sim::FrameError& e) {
    std::string s;
    for (const Eigen::Vector3d* v : {&e.e_theta, &e.sigma_theta, &e.e_p, &e.sigma_p})
      for (int i = 0; i < 3; ++i) s += "," + io::format17((*v)(i));
    return s + "," + io::format17(e.nees_ori) + "," + io::format17(e.nees_pos) + "," + io::format17(e.yaw_err_deg) + "," +
           io::format17(e.tilt_err_deg);
  };
  for (const auto& e : coopnav.frames) {
    std::string line = io::format17(e.t) + cols(e);
    if (openvins) {
      auto it = ov.lower_bound(e.t - 1e-6);
      if (it == ov.end() || std::abs(it->first - e.t) > 1e-6) continue;  // a frame OpenVINS did not report
      line += cols(*it->second);
    }
    f.write_line(line);
  }
}

struct StreamOutcome {
  nlohmann::json summary;
  TrajectoryEvaluation coopnav;
  std::optional<TrajectoryEvaluation> openvins;
  double ms_per_frame = 0.0;
  std::optional<double> openvins_ms_per_frame;
};

/// Runs one stream into `dir` and evaluates both estimate files.
StreamOutcome run_one_stream(const datasets::OpenVinsStream& stream, const fs::path& dir, bool online_calibration = false) {
  fs::remove_all(dir);
  const fs::path agent = io::agent_dir(dir, kRobot);
  fs::create_directories(agent);
  const std::string load_before = load_average();
  std::vector<vio_sim::RunRecord> records;
  vio_sim::StreamRunResult run;
  {
    io::TumWriter est(agent / "estimate.tum"), truth(agent / "truth.tum");
    io::StateCsvWriter state(agent / "state.csv", vio::State::kImuSize);
    FrameStatus status(stream.name, stream.frames.size());
    // The record of a frame as the simulated runs write it (vio.csv); the truth is the stream's at that frame.
    const auto to_hamilton = [](const vio::JplQuat& q_I_G) { return Eigen::Quaterniond(vio::jpl_to_rot(q_I_G).transpose()); };
    run = vio_sim::run_stream(stream, [&](const vio_sim::StreamFrameRecord& r) {
      const auto& g = stream.truth.at(static_cast<std::size_t>(r.frame)).imu;
      vio_sim::RunRecord rec;
      rec.frame = r.frame;
      rec.t = r.pose.t;
      const Eigen::Vector3d e_th = vio::jpl_error(g.q_I_G, r.pose.q_I_G), e_p = g.p_G_I - r.pose.p_G_I;
      rec.ori_err_deg = e_th.norm() * 180.0 / M_PI;
      rec.pos_err_m = e_p.norm();
      rec.nees_ori = e_th.dot(r.pose.P_theta.ldlt().solve(e_th));
      rec.nees_pos = e_p.dot(r.pose.P_pos.ldlt().solve(e_p));
      rec.pos_sigma_m = std::sqrt(r.pose.P_pos.trace());
      rec.features_used = r.result.msckf.features_used;
      rec.features_rejected = r.result.msckf.rejected_chi2 + r.result.msckf.rejected_triangulation;
      rec.features_rejected_chi2 = r.result.msckf.rejected_chi2;
      rec.ms_propagation = r.result.t_propagation_ms;
      rec.ms_update = r.result.t_update_ms;
      rec.ms_marginalization = r.result.t_marginalization_ms;
      rec.p_est = r.pose.p_G_I;
      rec.p_true = g.p_G_I;
      rec.q_est = to_hamilton(r.pose.q_I_G);
      rec.q_true = to_hamilton(g.q_I_G);
      records.push_back(rec);
      est.write_pose3(rec.t, rec.p_est, rec.q_est);
      truth.write_pose3(rec.t, rec.p_true, rec.q_true);
      state.write(r.pose.t, r.frame + 1, r.x, r.P);
      status.frame(static_cast<std::size_t>(r.frame) + 1);
    }, online_calibration);
  }
  vio_sim::write_records_csv(agent / "vio.csv", records);

  StreamOutcome out;
  out.coopnav = vio_sim::evaluate_trajectory(vio_sim::read_state_csv_poses(agent / "state.csv"), stream.truth);
  out.ms_per_frame = run.ms_per_frame();
  if (!stream.openvins.empty()) out.openvins = vio_sim::evaluate_trajectory(vio_sim::openvins_poses(stream), stream.truth);
  if (stream.timing) out.openvins_ms_per_frame = stream.timing->per_frame_ms;
  write_errors_csv(dir / "errors.csv", out.coopnav, out.openvins ? &*out.openvins : nullptr);

  double prop = 0, upd = 0, marg = 0;
  long used = 0, rejected = 0;
  for (const auto& r : records) {
    prop += r.ms_propagation, upd += r.ms_update, marg += r.ms_marginalization;
    used += r.features_used, rejected += r.features_rejected_chi2;
  }
  const double n = std::max<double>(1.0, static_cast<double>(records.size()));
  auto& s = out.summary;
  s["type"] = "openvins_stream";
  s["stream"] = stream.name;
  s["dataset"] = fs::absolute(stream.directory).string();
  s["frames"] = stream.frames.size();
  s["imu_samples"] = stream.imu.size();
  s["observations"] = stream.observation_count();
  s["metadata"] = {{"tool", "coopnav"},
                   {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                   {"optimized_build", kOptimizedBuild},
                   {"load_average_before", load_before},
                   {"load_average_after", load_average()},
                   {"definitions",
                    "no alignment; e_theta = -Log(R_GtoI_true R_GtoI_est^T) (IMU frame), e_p = p_true - p_est; "
                    "rmse = sqrt(mean over frames |e|^2); yaw = G-z component of R_I_G_true^T e_theta, tilt = the rest; anees = mean NEES over frames (3 dof), bounds "
                    "chi2_3(0.025), chi2_3(0.975) of one run; coopnav from agent_1/state.csv, openvins from "
                    "openvins_estimate.csv, both against groundtruth.csv"}};
  s["settings"] = {{"max_clones", 12}, {"fej", true}, {"chi2_multiplier", 1.0}, {"pixel_sigma", stream.calibration.pixel_sigma},
                   {"calibration", online_calibration ? "online (extrinsics, intrinsics; time offset fixed), from camera.yaml with "
                                                       "coopnav's default prior"
                                                     : "fixed (camera.yaml)"}, {"measurements", "raw distorted pixels u,v, coopnav radtan"},
                   {"zupt", false}};
  s["coopnav"] = metrics_json(out.coopnav);
  s["coopnav"]["ms_per_frame"] = out.ms_per_frame;
  s["coopnav"]["ms_per_frame_by_phase"] = {{"propagation", prop / n}, {"update", upd / n}, {"marginalization", marg / n}};
  s["coopnav"]["features_used_per_frame"] = static_cast<double>(used) / n;
  s["coopnav"]["features_rejected_chi2"] = rejected;
  s["coopnav"]["wall_time_s"] = run.wall_s;
  if (out.openvins) s["openvins"] = metrics_json(*out.openvins);
  if (out.openvins_ms_per_frame) s["openvins"]["ms_per_frame"] = *out.openvins_ms_per_frame;
  io::write_json_atomic(dir / "summary.json", s);
  return out;
}

void print_header() {
  std::printf("%-26s %-9s %6s %9s %8s %8s %8s %9s %9s %17s %8s\n", "stream", "estimator", "frames", "ori deg", "pos m",
              "yaw deg", "tilt deg", "ANEES ori", "ANEES pos", "95% bounds", "ms/frame");
}

void print_row(const std::string& name, const char* who, std::size_t frames, double ori, double pos, double yaw,
               double tilt, double no, double np, const eval::ChiSquareBounds& b, std::optional<double> ms) {
  const auto flag = [&](double v) { return b.contains(v) ? " " : "!"; };
  char ms_text[32] = "-";
  if (ms) std::snprintf(ms_text, sizeof ms_text, "%.2f", *ms);
  std::printf("%-26s %-9s %6zu %9.3f %8.3f %8.3f %8.3f %8.2f%s %8.2f%s [%6.3f, %6.3f] %8s\n", name.c_str(), who, frames,
              ori, pos, yaw, tilt, no, flag(no), np, flag(np), b.lower, b.upper, ms_text);
}

void print_outcome(const std::string& name, const StreamOutcome& o) {
  const auto& c = o.coopnav;
  print_row(name, "coopnav", c.frames.size(), c.rmse_ori_deg, c.rmse_pos_m, c.rmse_yaw_deg, c.rmse_tilt_deg, c.anees_ori, c.anees_pos, c.bounds, o.ms_per_frame);
  if (o.openvins) {
    const auto& v = *o.openvins;
    print_row(name, "OpenVINS", v.frames.size(), v.rmse_ori_deg, v.rmse_pos_m, v.rmse_yaw_deg, v.rmse_tilt_deg, v.anees_ori, v.anees_pos, v.bounds,
              o.openvins_ms_per_frame);
  }
}

/// The stream directories of `dirs`: each is a stream, or a folder whose sub-directories (sorted) are streams.
std::vector<fs::path> stream_dirs(const std::vector<std::string>& dirs) {
  std::vector<fs::path> out;
  for (const auto& d : dirs) {
    if (datasets::is_openvins_stream(d)) {
      out.emplace_back(d);
      continue;
    }
    std::vector<fs::path> sub;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.is_directory() && datasets::is_openvins_stream(e.path().string())) sub.push_back(e.path());
    if (sub.empty()) {
      throw datasets::DatasetError(d, 0, "neither an OpenVINS stream (imu.csv, features.csv, camera.yaml) nor a "
                                         "directory of such streams");
    }
    std::sort(sub.begin(), sub.end());
    out.insert(out.end(), sub.begin(), sub.end());
  }
  return out;
}

}  // namespace

void run_openvins_stream(const std::string& dataset, const std::string& out_option, bool plots) {
  const auto stream = datasets::read_openvins_stream(dataset);
  const fs::path out = out_option.empty() ? fs::path("runs") / ("run_" + stream.name + "_" + utc_stamp("%Y%m%d-%H%M%S"))
                                          : fs::path(out_option);
  spdlog::info("run: OpenVINS stream '{}' ({} frames, {} IMU samples, {} observations), coopnav msckf in process -> {}",
               stream.name, stream.frames.size(), stream.imu.size(), stream.observation_count(), out.string());
  auto o = run_one_stream(stream, out);
  if (plots) plot_and_list(out, "plot_stream.py", o.summary);
  print_header();
  print_outcome(stream.name, o);
  std::printf("load average (1, 5, 15 min): %s before, %s after\n",
              o.summary["metadata"]["load_average_before"].get<std::string>().c_str(),
              o.summary["metadata"]["load_average_after"].get<std::string>().c_str());
  std::printf("results in %s\n", out.string().c_str());
  std::fflush(stdout);
}

void run_openvins_streams_mc(const std::vector<std::string>& datasets, const std::string& out_option, bool plots,
                             bool online_calibration) {
  const auto dirs = stream_dirs(datasets);
  const fs::path out = out_option.empty() ? fs::path("runs") / ("mc_openvins_streams_" + utc_stamp("%Y%m%d-%H%M%S"))
                                          : fs::path(out_option);
  fs::create_directories(out);
  spdlog::info("mc: {} OpenVINS streams, one after the other -> {}", dirs.size(), out.string());
  nlohmann::json summary;
  summary["type"] = "openvins_streams";
  summary["metadata"] = {{"tool", "coopnav mc"}, {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                         {"optimized_build", kOptimizedBuild}, {"load_average_before", load_average()}};
  // Per trajectory (name without _s<seed>), in order of first appearance.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const StreamOutcome*>> groups;
  std::vector<std::pair<std::string, StreamOutcome>> outcomes;
  outcomes.reserve(dirs.size());
  for (const auto& d : dirs) {
    const auto stream = datasets::read_openvins_stream(d.string());
    outcomes.emplace_back(stream.name, run_one_stream(stream, out / stream.name, online_calibration));
    if (plots) plot_and_list(out / stream.name, "plot_stream.py", outcomes.back().second.summary);
    summary["streams"][stream.name] = outcomes.back().second.summary;
  }
  print_header();
  for (const auto& [name, o] : outcomes) {
    print_outcome(name, o);
    const std::string traj = std::regex_replace(name, std::regex("_s[0-9]+$"), "");
    if (!groups.count(traj)) order.push_back(traj);
    groups[traj].push_back(&o);
  }
  for (const auto& traj : order) {
    const auto& g = groups[traj];
    std::vector<TrajectoryEvaluation> c, v;
    double ms = 0, ov_ms = 0;
    bool have_ov = true, have_ov_ms = true;
    for (const auto* o : g) {
      c.push_back(o->coopnav);
      ms += o->ms_per_frame;
      have_ov = have_ov && o->openvins.has_value();
      if (o->openvins) v.push_back(*o->openvins);
      have_ov_ms = have_ov_ms && o->openvins_ms_per_frame.has_value();
      if (o->openvins_ms_per_frame) ov_ms += *o->openvins_ms_per_frame;
    }
    const double n = static_cast<double>(g.size());
    const std::string label = traj + " mean (" + std::to_string(g.size()) + ")";
    const auto mc = vio_sim::mean_evaluation(c);
    print_row(label, "coopnav", c.front().frames.size(), mc.rmse_ori_deg, mc.rmse_pos_m, mc.rmse_yaw_deg, mc.rmse_tilt_deg,
              mc.anees_ori, mc.anees_pos, mc.bounds, ms / n);
    nlohmann::json j = {{"streams", g.size()},       {"ori_rmse_deg", mc.rmse_ori_deg}, {"pos_rmse_m", mc.rmse_pos_m},
                        {"yaw_rmse_deg", mc.rmse_yaw_deg}, {"tilt_rmse_deg", mc.rmse_tilt_deg},
                        {"anees_ori", mc.anees_ori}, {"anees_pos", mc.anees_pos},       {"anees_bounds", {mc.bounds.lower, mc.bounds.upper}},
                        {"ms_per_frame", ms / n}};
    summary["means"][traj]["coopnav"] = j;
    if (have_ov) {
      const auto mv = vio_sim::mean_evaluation(v);
      print_row(label, "OpenVINS", v.front().frames.size(), mv.rmse_ori_deg, mv.rmse_pos_m, mv.rmse_yaw_deg,
                mv.rmse_tilt_deg, mv.anees_ori, mv.anees_pos, mv.bounds, have_ov_ms ? std::optional<double>(ov_ms / n) : std::nullopt);
      summary["means"][traj]["openvins"] = {{"ori_rmse_deg", mv.rmse_ori_deg}, {"pos_rmse_m", mv.rmse_pos_m},
                                            {"yaw_rmse_deg", mv.rmse_yaw_deg}, {"tilt_rmse_deg", mv.rmse_tilt_deg},
                                            {"anees_ori", mv.anees_ori},       {"anees_pos", mv.anees_pos},
                                            {"anees_bounds", {mv.bounds.lower, mv.bounds.upper}}};
      if (have_ov_ms) summary["means"][traj]["openvins"]["ms_per_frame"] = ov_ms / n;
    }
  }
  summary["metadata"]["load_average_after"] = load_average();
  io::write_json_atomic(out / "summary.json", summary);
  std::printf("means: ANEES of the mean over M streams, bounds chi2_3M / M; '!': outside the 95 %% bounds\n");
  std::printf("load average (1, 5, 15 min): %s before, %s after\n",
              summary["metadata"]["load_average_before"].get<std::string>().c_str(),
              summary["metadata"]["load_average_after"].get<std::string>().c_str());
  std::printf("results in %s\n", out.string().c_str());
  std::fflush(stdout);
}

}  // namespace coopnav::cli

// `coopnav run --dataset DIR` on a EuRoC / TUM VI directory (ASL layout; asl/asl_run.hpp): the front end on cam0's
// images (and cam1's for the cooperative algorithms), the MSCKF in this process (the protocol nodes under the team
// runner, as `coopnav mc`; no DDS), started from the ground truth at the first image, and the figures of the field
// against the ground truth (docs/REAL_DATA.md).
//
// Algorithms: msckf alone runs robot 1 = cam0. With cec_vio or disc_vio the team is cam0 and cam1 (robots 1 and 2,
// one IMU: the body's), and msckf, if asked for too, runs the two independent filters of that team.
//
// RUN/ (one algorithm; several: RUN/<algorithm>/ each):
//   agent_<id>/estimate.tum          the filter's IMU pose at every image (TUM: t tx ty tz qx qy qz qw, dataset stamps)
//   agent_<id>/estimate_aligned.tum  the same after the 4-DoF alignment to the ground truth
//   agent_<id>/truth.tum             the ground truth interpolated at the same stamps
//   agent_<id>/state.csv             t (s since the first image), step, x (15), P (15x15), %.17g
//   summary.json                     front end, matching, and per robot: ATE, RPE, NEES, errors without alignment
// and RUN/summary.json over the algorithms when there are several.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

#include "commands.hpp"
#include "coopnav/asl/asl_run.hpp"
#include "coopnav/io/results.hpp"
#include "coopnav/protocol/algorithm.hpp"
#include "coopnav/vio/state.hpp"
#include "mc_output.hpp"

namespace coopnav::cli {

namespace {

namespace fs = std::filesystem;

/// A status line on stderr (every 0.2 s on a terminal, every 10 s otherwise).
void status(const std::string& what, int k, int total) {
  static auto last = std::chrono::steady_clock::now() - std::chrono::hours(1);
  const bool tty = ::isatty(2) == 1;
  const auto now = std::chrono::steady_clock::now();
  if (k != total && now - last < std::chrono::milliseconds(tty ? 200 : 10000)) return;
  last = now;
  std::fprintf(stderr, "%s%s: %d / %d%s", tty ? "\r" : "", what.c_str(), k, total, tty ? "   " : "\n");
  if (tty && k == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

nlohmann::json stats_json(const eval::Stats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"median", s.median}, {"rmse", s.rmse}, {"min", s.min}, {"max", s.max}};
}

nlohmann::json rpe_json(const std::vector<eval::RpeErrors>& v, const char* unit) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& e : v) {
    j.push_back({{std::string("segment_") + unit, e.length},
                 {"segments", e.translation.size()},
                 {"translation_m", stats_json(eval::statistics(e.translation))},
                 {"rotation_deg", stats_json(eval::statistics(e.rotation_deg))}});
  }
  return j;
}

nlohmann::json evaluation_json(const asl::AslEvaluation& e) {
  const auto& a = e.ate.alignment;
  return {{"frames", e.frames},
          {"duration_s", e.duration_s},
          {"path_length_m", e.path_length_m},
          {"ate", {{"alignment", a.method},
                   {"yaw_deg", a.yaw * 180.0 / M_PI},
                   {"translation_m", {a.t.x(), a.t.y(), a.t.z()}},
                   {"truth_horizontal_spread_m", a.horizontal_spread_m},
                   {"position_rmse_m", e.ate.rmse_position_m},
                   {"orientation_rmse_deg", e.ate.rmse_orientation_deg}}},
          {"unaligned", {{"position_rmse_m", e.rmse_position_m},
                         {"orientation_rmse_deg", e.rmse_orientation_deg},
                         {"final_position_m", e.final_position_m},
                         {"final_orientation_deg", e.final_orientation_deg},
                         {"max_position_m", e.max_position_m}}},
          {"anees_ori", e.anees_ori},
          {"anees_pos", e.anees_pos},
          {"rpe_distance", rpe_json(e.rpe_distance, "m")},
          {"rpe_time", rpe_json(e.rpe_time, "s")},
          {"features_used_per_frame", e.features_used_per_frame},
          {"features_rejected_per_frame", e.features_rejected_per_frame},
          {"zupt_frames", e.zupt_frames},
          {"filter_ms_per_frame", e.ms_per_frame}};
}

nlohmann::json input_json(const asl::AslInput& in, const asl::AslOptions& o) {
  nlohmann::json j;
  j["dataset"] = fs::absolute(in.sequence.root).string();
  j["ground_truth"] = in.sequence.ground_truth_source;
  j["first_image_ns"] = in.t0_ns;
  j["front_end_wall_s"] = in.front_end_s;
  for (const auto& c : in.sequence.cameras) {
    if (!c.skipped_lines.empty()) j["skipped_data_csv_lines"][c.name] = c.skipped_lines;
  }
  for (const auto& t : in.tracks) {
    j["front_end"][t.camera] = {{"frames", t.frames},
                                {"features_per_frame", t.features_per_frame},
                                {"track_ids", t.track_ids},
                                {"mean_track_length", t.mean_track_length},
                                {"ms_per_image_p50", t.ms_p50},
                                {"ms_per_image_p95", t.ms_p95},
                                {"imread_ms_per_image", t.imread_ms}};
  }
  if (in.cross) {
    const auto& c = *in.cross;
    j["cross_matching"] = {{"pairs", c.pairs},
                           {"candidates", c.candidates},
                           {"matches", c.matches},
                           {"matches_per_pair", c.matches_per_pair()},
                           {"consistent_with_stereo_geometry", c.consistent},
                           {"precision", c.precision()},
                           {"associations", c.associations},
                           {"association_observations", c.association_observations},
                           {"association_consistent", c.association_consistent},
                           {"ms_per_pair_p50", c.ms_p50},
                           {"ms_per_pair_p95", c.ms_p95},
                           {"definition", "consistent: Sampson error of the cam0-cam1 epipolar geometry of the two T_BS "
                                          "below 2 px and a triangulated depth of 0.3-30 m"}};
  }
  j["settings"] = {{"max_clones", o.max_clones}, {"pixel_sigma", o.pixel_sigma}, {"fej", true},
                   {"zupt", o.zupt}, {"calibration", "fixed (sensor.yaml)"},
                   {"initial_state", "ground truth at the first image (pose, velocity, biases where the file has them)"},
                   {"initial_sigmas", {{"theta_rad", o.sigma_theta}, {"pos_m", o.sigma_pos},
                                       {"vel_m_s", o.sigma_vel}, {"bg_rad_s", o.sigma_bg},
                                       {"ba_m_s2", o.sigma_ba}}},
                   {"imu_noise", {{"gyro_white", in.run.vio_robots.begin()->second.options.noise.sigma_g},
                                  {"gyro_walk", in.run.vio_robots.begin()->second.options.noise.sigma_wg},
                                  {"accel_white", in.run.vio_robots.begin()->second.options.noise.sigma_a},
                                  {"accel_walk", in.run.vio_robots.begin()->second.options.noise.sigma_wa}}},
                   {"window", {o.start_s, o.duration_s}}};
  if (in.run.vio_robots.size() > 1) {
    j["settings"]["shared_imu"] = "both robots are fed the same imu0 samples: their propagation noise is one noise, "
                                  "which CEC-VIO's joint covariance and DISC-VIO's CI weights treat as independent";
  }
  return j;
}

/// Runs one algorithm into `dir`; its summary.
nlohmann::json run_algorithm(const asl::AslInput& in, const std::string& algorithm, const fs::path& dir) {
  fs::remove_all(dir);
  std::map<int, std::unique_ptr<io::TumWriter>> est, truth;
  std::map<int, std::unique_ptr<io::StateCsvWriter>> state;
  for (const auto& [id, _] : in.run.vio_robots) {
    const auto a = io::agent_dir(dir, id);
    fs::create_directories(a);
    est[id] = std::make_unique<io::TumWriter>(a / "estimate.tum");
    truth[id] = std::make_unique<io::TumWriter>(a / "truth.tum");
    state[id] = std::make_unique<io::StateCsvWriter>(a / "state.csv", vio::State::kImuSize);
  }
  const int total = static_cast<int>(in.run.num_steps());
  const auto run = asl::run_asl(in, algorithm, [&](int id, const asl::AslFrameRecord& r) {
    const double t = static_cast<double>(r.t_ns) * 1e-9;
    est[id]->write_pose3(t, r.estimate.p_G_I, r.estimate.q_G_I);
    truth[id]->write_pose3(t, r.truth.p_G_I, r.truth.q_G_I);
    state[id]->write(static_cast<double>(r.t_ns - in.t0_ns) * 1e-9, r.frame + 1, r.x, r.P);
    if (id == 1) status(algorithm, r.frame + 1, total);
  });
  nlohmann::json s;
  s["algorithm"] = run.algorithm;
  s["wall_time_s"] = run.wall_s;
  for (const auto& [id, records] : run.robots) {
    const auto ev = asl::evaluate_asl(records);
    io::TumWriter aligned(io::agent_dir(dir, id) / "estimate_aligned.tum");
    for (const auto& r : records) {
      const auto p = ev.ate.alignment.apply(r.estimate);
      aligned.write_pose3(static_cast<double>(r.t_ns) * 1e-9, p.p_G_I, p.q_G_I);
    }
    s["robots"][std::to_string(id)] = evaluation_json(ev);
    s["robots"][std::to_string(id)]["camera"] = in.camera_of.at(id);
  }
  return s;
}

void print_table(const std::vector<nlohmann::json>& runs) {
  std::printf("\n%-9s %5s %-5s %6s %10s %10s %10s %10s %9s %9s %12s %9s\n", "algorithm", "robot", "cam", "frames",
              "ATE pos m", "ATE ori deg", "final m", "final deg", "ANEES ori", "ANEES pos", "RPE 1 s m", "feat/img");
  std::printf("%s\n", std::string(118, '-').c_str());
  for (const auto& s : runs) {
    for (const auto& [id, r] : s["robots"].items()) {
      double rpe1 = 0.0;
      for (const auto& e : r["rpe_time"])
        if (e["segment_s"].get<double>() == 1.0) rpe1 = e["translation_m"]["rmse"].get<double>();
      std::printf("%-9s %5s %-5s %6d %10.4f %10.3f %10.4f %10.3f %9.2f %9.2f %12.4f %9.1f\n",
                  s["algorithm"].get<std::string>().c_str(), id.c_str(), r["camera"].get<std::string>().c_str(),
                  r["frames"].get<int>(), r["ate"]["position_rmse_m"].get<double>(),
                  r["ate"]["orientation_rmse_deg"].get<double>(), r["unaligned"]["final_position_m"].get<double>(),
                  r["unaligned"]["final_orientation_deg"].get<double>(), r["anees_ori"].get<double>(),
                  r["anees_pos"].get<double>(), rpe1, r["features_used_per_frame"].get<double>());
    }
  }
}

}  // namespace

void run_asl_dataset(const AslRunCliOptions& o) {
  std::vector<std::string> algorithms;
  for (const auto& a : o.algorithms) {
    const auto name = protocol::algorithm_from_string(a).name();
    if (name != "msckf" && name != "cec_vio" && name != "disc_vio")
      throw std::invalid_argument("--algorithms: an ASL dataset runs msckf, cec_vio or disc_vio, not " + a);
    if (std::find(algorithms.begin(), algorithms.end(), name) != algorithms.end())
      throw std::invalid_argument("--algorithms: " + name + " given twice");
    algorithms.push_back(name);
  }
  if (algorithms.empty()) algorithms = {"msckf"};
  asl::AslOptions opt;
  if (!o.ground_truth.empty()) opt.ground_truth = o.ground_truth;
  if (!o.window.empty()) {
    if (o.window.size() != 2) throw std::invalid_argument("--window: START,DURATION");
    opt.start_s = o.window[0];
    opt.duration_s = o.window[1];
  }
  opt.zupt = o.zupt;
  opt.two_robots = std::any_of(algorithms.begin(), algorithms.end(), [](const std::string& a) { return a != "msckf"; });
  const auto input = asl::make_asl_input(o.dataset, opt, [](int k, int n) { status("front end", k, n); });
  const fs::path out = o.out.empty() ? fs::path("runs") / ("run_asl_" + utc_stamp("%Y%m%d-%H%M%S")) : fs::path(o.out);
  for (const auto& c : input.sequence.cameras) {
    if (!c.skipped_lines.empty()) {
      spdlog::warn("{}/{}/data.csv: {} rows skipped, their image files are absent (first at line {})",
                   input.sequence.root, c.name, c.skipped_lines.size(), c.skipped_lines.front());
    }
  }
  spdlog::info("run: ASL dataset {} ({} robot(s), {} images each, ground truth {}) -> {}", input.sequence.root,
               input.run.vio_robots.size(), input.run.num_steps(), input.sequence.ground_truth_source, out.string());
  nlohmann::json summary;
  summary["type"] = "asl";
  summary["metadata"] = {{"tool", "coopnav run --dataset"}, {"created_utc", utc_stamp("%Y-%m-%dT%H:%M:%SZ")},
                         {"optimized_build", kOptimizedBuild},
                         {"definitions",
                          "ate: 4-DoF (position + yaw) alignment of the estimate to the ground truth (eval/alignment.hpp; "
                          "first-pose alignment when the truth's horizontal spread is below 0.1 m), RMSE over images; "
                          "unaligned: the filter's errors as they are (it starts at the truth), e_theta = "
                          "-Log(R_I_G_true R_I_G_est^T); anees: 3 dof each; rpe_distance: segments in metres along the "
                          "truth (ov_eval's lengths), rpe_time: segments in seconds (eval/rpe.hpp)"}};
  summary["input"] = input_json(input, opt);
  std::vector<nlohmann::json> runs;
  for (const auto& a : algorithms) {
    const fs::path dir = algorithms.size() == 1 ? out : out / a;
    auto s = run_algorithm(input, a, dir);
    if (algorithms.size() > 1) {
      nlohmann::json one = summary;
      one["run"] = s;
      io::write_json_atomic(dir / "summary.json", one);
    }
    summary["algorithms"][a] = s;
    runs.push_back(std::move(s));
  }
  io::write_json_atomic(out / "summary.json", summary);
  if (input.cross) {
    const auto& c = *input.cross;
    std::printf("cam0 <-> cam1: %.1f matches per stereo pair (%ld candidates over %d pairs), %.1f %% consistent with "
                "the stereo geometry; %ld cam1 tracks share a cam0 id (%.1f %% of %ld pair observations consistent)\n",
                c.matches_per_pair(), c.candidates, c.pairs, 100.0 * c.precision(), c.associations,
                c.association_observations ? 100.0 * c.association_consistent / c.association_observations : 0.0,
                c.association_observations);
  }
  print_table(runs);
  std::printf("results in %s\n", out.string().c_str());
  std::fflush(stdout);
}

}  // namespace coopnav::cli

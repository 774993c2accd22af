#include "vio_agent.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <thread>

#include "coopnav/io/results.hpp"
#include "coopnav/io/vio_scenario.hpp"
#include "coopnav/vio_sim/evaluation.hpp"
#include "coopnav/vio_sim/team.hpp"

namespace coopnav::agent {

int run_vio_agent(const VioAgentOptions& o, const volatile std::sig_atomic_t& stop) {
  using Clock = std::chrono::steady_clock;
  const auto wall_start = Clock::now();
  try {
    const io::VioScenario s = io::load_vio_scenario(o.scenario);
    const vio_sim::VioTeam team = vio_sim::make_team(s, o.run);
    std::size_t me = team.members.size();
    for (std::size_t i = 0; i < team.members.size(); ++i)
      if (team.members[i].id == o.id) me = i;
    if (me == team.members.size()) throw std::invalid_argument("robot " + std::to_string(o.id) + " is not in " + o.scenario);
    const auto& sim = team.sims[me];
    const auto dir = io::agent_dir(o.out_dir, o.id);
    std::filesystem::create_directories(dir);
    io::TumWriter est(dir / "estimate.tum"), truth(dir / "truth.tum");
    // state.csv: x = [Log(R_G_I) (3), p_G_I (3), v_G_I (3), b_g (3), b_a (3)] in the order of the IMU error state,
    // P = the 15x15 IMU block of the filter covariance (dtheta: JPL error in the IMU frame, quat.hpp).
    io::StateCsvWriter state(dir / "state.csv", 15);
    spdlog::info("agent {}: msckf on VIO scenario {} run {}, {} frames", o.id, s.name, o.run, sim.frames().size());
    const double t0 = sim.frames().empty() ? 0.0 : sim.frames().front().t_cam;
    long k = 0;
    auto last_status = Clock::now();
    const auto on_frame = [&](const vio_sim::RunRecord& r, const vio::State& st) {
      if (stop) throw std::runtime_error("interrupted");
      if (o.pace > 0) {
        const auto due = wall_start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((r.t - t0) / o.pace));
        std::this_thread::sleep_until(due);
      }
      est.write_pose3(r.t, r.p_est, r.q_est);
      truth.write_pose3(r.t, r.p_true, r.q_true);
      Eigen::VectorXd x(15);
      const Eigen::AngleAxisd aa(r.q_est);
      x << aa.angle() * aa.axis(), st.imu.p_G_I, st.imu.v_G_I, st.imu.b_g, st.imu.b_a;
      state.write(r.t, k++, x, st.P.topLeftCorner<15, 15>());
      if (Clock::now() - last_status > std::chrono::seconds(5)) {
        spdlog::info("agent {}: frame {} of {}", o.id, k, sim.frames().size());
        last_status = Clock::now();
      }
    };
    const auto result = vio_sim::run_vio(sim, team.options, team.members[me].initial, on_frame);
    vio_sim::write_records_csv(dir / "vio.csv", result.records);
    const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();
    nlohmann::json t;
    t["robot"] = o.id;
    t["algorithm"] = "msckf";
    t["steps_completed"] = k;
    t["sent_total"] = {{"messages", 0}, {"bytes", 0}};
    t["received_total"] = {{"messages", 0}, {"bytes", 0}};
    t["note"] = "independent VIO: no messages";
    t["wall_time_s"] = wall;
    io::write_json_atomic(dir / "traffic.json", t);
    spdlog::info("agent {}: finished {} frames in {:.2f} s: RMSE {:.3f} deg {:.3f} m", o.id, k, wall,
                 result.rmse_ori_deg, result.rmse_pos_m);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("agent {}: {}", o.id, e.what());
    return 1;
  }
}

}  // namespace coopnav::agent

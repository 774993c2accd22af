#include "coopnav/vio_sim/evaluation.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "coopnav/eval/metrics.hpp"
#include "coopnav/eval/rpe.hpp"
#include "coopnav/io/results.hpp"

namespace coopnav::vio_sim {

namespace {
constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;

template <class T>
void grow(std::vector<T>& v, std::size_t n, const T& value) {
  if (v.size() < n) v.resize(n, value);
}
}  // namespace

const std::vector<std::string>& calib_names() {
  static const std::vector<std::string> names = {"dt",   "th_x", "th_y", "th_z", "p_x", "p_y", "p_z", "fx",
                                                 "fy",   "cx",   "cy",   "k1",   "k2",  "k3",  "k4"};
  return names;
}

void VioMonteCarlo::add(int robot, const RunResult& run, double compute_s) {
  Robot& a = robots_[robot];
  const bool first = a.runs == 0;
  ++a.runs;
  std::size_t frames = 0;
  for (const auto& r : run.records) frames = std::max(frames, static_cast<std::size_t>(r.frame) + 1);
  grow(a.n, frames, 0);
  for (auto* v : {&a.t, &a.ori2, &a.pos2, &a.nees_o, &a.nees_p}) grow(*v, frames, 0.0);
  for (auto* v : {&a.first_o, &a.first_p, &a.first_no, &a.first_np}) grow(*v, frames, std::nan(""));
  for (auto* v : {&a.calib2, &a.calib_sigma}) grow(*v, frames, CalibVector::Zero().eval());
  for (auto* v : {&a.first_calib, &a.first_sigma}) grow(*v, frames, CalibVector::Constant(std::nan("")).eval());
  for (auto* v : {&a.first_p_true, &a.first_p_est}) grow(*v, frames, Eigen::Vector3d::Constant(std::nan("")).eval());
  std::vector<eval::Pose3> truth, est;
  for (const auto& r : run.records) {
    const auto k = static_cast<std::size_t>(r.frame);
    a.n[k] += 1;
    a.t[k] = r.t;
    a.ori2[k] += r.ori_err_deg * r.ori_err_deg;
    a.pos2[k] += r.pos_err_m * r.pos_err_m;
    a.nees_o[k] += r.nees_ori;
    a.nees_p[k] += r.nees_pos;
    a.calib2[k] += r.calib_err.cwiseAbs2();
    a.calib_sigma[k] += r.calib_sigma;
    if (first) {
      a.first_o[k] = r.ori_err_deg;
      a.first_p[k] = r.pos_err_m;
      a.first_no[k] = r.nees_ori;
      a.first_np[k] = r.nees_pos;
      a.first_calib[k] = r.calib_err;
      a.first_sigma[k] = r.calib_sigma;
      a.first_p_true[k] = r.p_true;
      a.first_p_est[k] = r.p_est;
    }
    a.ms_prop += r.ms_propagation;
    a.ms_upd += r.ms_update;
    a.ms_marg += r.ms_marginalization;
    truth.push_back(eval::Pose3{r.p_true, r.q_true});
    est.push_back(eval::Pose3{r.p_est, r.q_est});
  }
  a.frames += static_cast<double>(run.records.size());
  if (run.records.size() > 1) a.sim_seconds += run.records.back().t - run.records.front().t;
  a.compute_s += compute_s;
  a.features_used += run.features_used;
  a.rejected_chi2 += run.features_rejected_chi2;
  a.rpe_t.resize(segments_.size());
  a.rpe_r.resize(segments_.size());
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto e = eval::relative_pose_error(truth, est, segments_[s]);
    a.rpe_t[s].insert(a.rpe_t[s].end(), e.translation.begin(), e.translation.end());
    a.rpe_r[s].insert(a.rpe_r[s].end(), e.rotation_deg.begin(), e.rotation_deg.end());
  }
}

int VioMonteCarlo::runs(int robot) const {
  auto it = robots_.find(robot);
  return it == robots_.end() ? 0 : it->second.runs;
}

std::vector<int> VioMonteCarlo::robots() const {
  std::vector<int> ids;
  for (const auto& [id, r] : robots_) ids.push_back(id);
  return ids;
}

nlohmann::json VioMonteCarlo::summary(int robot) const {
  const Robot& a = robots_.at(robot);
  const auto bounds = eval::anees_bounds(3, a.runs);
  double rmse_o_avg = 0, rmse_p_avg = 0, o2 = 0, p2 = 0, an_o = 0, an_p = 0, samples = 0, steps = 0;
  double in_o = 0, in_p = 0, max_o = 0, max_p = 0;
  for (std::size_t k = 0; k < a.n.size(); ++k) {
    if (!a.n[k]) continue;
    const double n = a.n[k];
    rmse_o_avg += std::sqrt(a.ori2[k] / n);
    rmse_p_avg += std::sqrt(a.pos2[k] / n);
    o2 += a.ori2[k];
    p2 += a.pos2[k];
    samples += n;
    const double ao = a.nees_o[k] / n, ap = a.nees_p[k] / n;
    an_o += ao;
    an_p += ap;
    max_o = std::max(max_o, ao);
    max_p = std::max(max_p, ap);
    const auto b = eval::anees_bounds(3, a.n[k]);
    in_o += b.contains(ao) ? 1 : 0;
    in_p += b.contains(ap) ? 1 : 0;
    steps += 1;
  }
  nlohmann::json j;
  j["runs"] = a.runs;
  j["frames"] = steps;
  j["ori_rmse_deg"] = steps ? rmse_o_avg / steps : 0.0;
  j["pos_rmse_m"] = steps ? rmse_p_avg / steps : 0.0;
  j["ori_rms_all_deg"] = samples ? std::sqrt(o2 / samples) : 0.0;
  j["pos_rms_all_m"] = samples ? std::sqrt(p2 / samples) : 0.0;
  j["anees_ori"] = steps ? an_o / steps : 0.0;
  j["anees_pos"] = steps ? an_p / steps : 0.0;
  j["anees_ori_max"] = max_o;
  j["anees_pos_max"] = max_p;
  j["anees_bounds"] = {bounds.lower, bounds.upper};
  j["anees_ori_inside"] = bounds.contains(j["anees_ori"].get<double>());
  j["anees_pos_inside"] = bounds.contains(j["anees_pos"].get<double>());
  j["anees_ori_inside_fraction"] = steps ? in_o / steps : 0.0;
  j["anees_pos_inside_fraction"] = steps ? in_p / steps : 0.0;
  const double fr = std::max(1.0, a.frames);
  const double ms_total = (a.ms_prop + a.ms_upd + a.ms_marg) / fr;
  j["ms_per_frame"] = {{"propagation", a.ms_prop / fr},
                       {"update", a.ms_upd / fr},
                       {"marginalization", a.ms_marg / fr},
                       {"total", ms_total}};
  j["simulated_s_per_run"] = a.sim_seconds / std::max(1, a.runs);
  j["compute_s_per_run"] = a.compute_s / std::max(1, a.runs);
  // real-time factor of the estimator: simulated time / estimator time (compute_s includes the simulator too)
  j["real_time_factor_estimator"] = ms_total > 0 ? a.sim_seconds / (ms_total * 1e-3 * a.frames) : 0.0;
  j["real_time_factor_with_simulator"] = a.compute_s > 0 ? a.sim_seconds / a.compute_s : 0.0;
  j["features_used_per_frame"] = a.features_used / fr;
  j["features_rejected_chi2_per_frame"] = a.rejected_chi2 / fr;
  nlohmann::json rpe = nlohmann::json::array();
  for (std::size_t s = 0; s < segments_.size() && s < a.rpe_t.size(); ++s) {
    const auto st = eval::statistics(a.rpe_t[s]);
    const auto sr = eval::statistics(a.rpe_r[s]);
    rpe.push_back({{"length_m", segments_[s]},
                   {"segments", st.count},
                   {"translation_m", {{"mean", st.mean}, {"median", st.median}, {"rmse", st.rmse}, {"max", st.max}}},
                   {"rotation_deg", {{"mean", sr.mean}, {"median", sr.median}, {"rmse", sr.rmse}, {"max", sr.max}}}});
  }
  j["rpe"] = rpe;
  // calibration at the last frame: RMSE over runs and mean sigma
  if (!a.n.empty() && a.n.back()) {
    const double n = a.n.back();
    nlohmann::json c;
    for (int i = 0; i < kCalibParams; ++i)
      c[calib_names()[static_cast<std::size_t>(i)]] = {{"rmse", std::sqrt(a.calib2.back()(i) / n)},
                                                       {"sigma", a.calib_sigma.back()(i) / n}};
    j["calibration_final"] = c;
  }
  return j;
}

void VioMonteCarlo::write_timeseries(const std::filesystem::path& path) const {
  io::LineFile f(path);
  std::string header =
      "frame,t,robot,runs,ori_rmse_deg,pos_rmse_m,anees_ori,anees_pos,first_ori_err_deg,first_pos_err_m,"
      "first_nees_ori,first_nees_pos,first_x_true,first_y_true,first_z_true,first_x_est,first_y_est,first_z_est";
  for (const auto& p : calib_names()) header += ",rmse_" + p + ",sigma_" + p + ",first_err_" + p + ",first_sigma_" + p;
  f.write_line(header);
  const auto g = [](double v) { return io::format17(v); };
  for (const auto& [id, a] : robots_) {
    for (std::size_t k = 0; k < a.n.size(); ++k) {
      if (!a.n[k]) continue;
      const double n = a.n[k];
      std::string line = std::to_string(k) + "," + g(a.t[k]) + "," + std::to_string(id) + "," + std::to_string(a.n[k]) +
                         "," + g(std::sqrt(a.ori2[k] / n)) + "," + g(std::sqrt(a.pos2[k] / n)) + "," +
                         g(a.nees_o[k] / n) + "," + g(a.nees_p[k] / n) + "," + g(a.first_o[k]) + "," + g(a.first_p[k]) +
                         "," + g(a.first_no[k]) + "," + g(a.first_np[k]);
      for (int i = 0; i < 3; ++i) line += "," + g(a.first_p_true[k](i));
      for (int i = 0; i < 3; ++i) line += "," + g(a.first_p_est[k](i));
      for (int i = 0; i < kCalibParams; ++i)
        line += "," + g(std::sqrt(a.calib2[k](i) / n)) + "," + g(a.calib_sigma[k](i) / n) + "," +
                g(a.first_calib[k](i)) + "," + g(a.first_sigma[k](i));
      f.write_line(line);
    }
  }
}

// ---- vio.csv -----------------------------------------------------------------------------------------------------

namespace {
const char* kRecordHeader =
    "frame,t,ori_err_deg,pos_err_m,nees_ori,nees_pos,pos_sigma_m,features_used,features_rejected,zupt,"
    "ms_propagation,ms_update,ms_marginalization,px_est,py_est,pz_est,qx_est,qy_est,qz_est,qw_est,px_true,py_true,"
    "pz_true,qx_true,qy_true,qz_true,qw_true";
}  // namespace

void write_records_csv(const std::filesystem::path& path, const std::vector<RunRecord>& records) {
  io::LineFile f(path);
  std::string header = kRecordHeader;
  for (const auto& p : calib_names()) header += ",err_" + p;
  for (const auto& p : calib_names()) header += ",sigma_" + p;
  f.write_line(header);
  const auto g = [](double v) { return io::format17(v); };
  for (const auto& r : records) {
    std::string l = std::to_string(r.frame) + "," + g(r.t) + "," + g(r.ori_err_deg) + "," + g(r.pos_err_m) + "," +
                    g(r.nees_ori) + "," + g(r.nees_pos) + "," + g(r.pos_sigma_m) + "," + std::to_string(r.features_used) +
                    "," + std::to_string(r.features_rejected) + "," + (r.zupt ? "1" : "0") + "," + g(r.ms_propagation) +
                    "," + g(r.ms_update) + "," + g(r.ms_marginalization);
    for (int i = 0; i < 3; ++i) l += "," + g(r.p_est(i));
    l += "," + g(r.q_est.x()) + "," + g(r.q_est.y()) + "," + g(r.q_est.z()) + "," + g(r.q_est.w());
    for (int i = 0; i < 3; ++i) l += "," + g(r.p_true(i));
    l += "," + g(r.q_true.x()) + "," + g(r.q_true.y()) + "," + g(r.q_true.z()) + "," + g(r.q_true.w());
    for (int i = 0; i < kCalibParams; ++i) l += "," + g(r.calib_err(i));
    for (int i = 0; i < kCalibParams; ++i) l += "," + g(r.calib_sigma(i));
    f.write_line(l);
  }
}

std::vector<RunRecord> read_records_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::string line;
  std::getline(in, line);  // header
  const std::size_t columns = 27 + 2 * kCalibParams;
  std::vector<RunRecord> out;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(cell, &used));
        if (used != cell.size()) throw std::invalid_argument(cell);
      } catch (const std::exception&) {
        throw std::runtime_error(path.string() + ":" + std::to_string(line_no) + ": not a number: '" + cell + "'");
      }
    }
    if (v.size() != columns)
      throw std::runtime_error(path.string() + ":" + std::to_string(line_no) + ": expected " + std::to_string(columns) +
                               " columns, got " + std::to_string(v.size()));
    RunRecord r;
    r.frame = static_cast<int>(v[0]);
    r.t = v[1];
    r.ori_err_deg = v[2];
    r.pos_err_m = v[3];
    r.nees_ori = v[4];
    r.nees_pos = v[5];
    r.pos_sigma_m = v[6];
    r.features_used = static_cast<int>(v[7]);
    r.features_rejected = static_cast<int>(v[8]);
    r.zupt = v[9] != 0.0;
    r.ms_propagation = v[10];
    r.ms_update = v[11];
    r.ms_marginalization = v[12];
    r.p_est = Eigen::Vector3d(v[13], v[14], v[15]);
    r.q_est = Eigen::Quaterniond(v[19], v[16], v[17], v[18]);
    r.p_true = Eigen::Vector3d(v[20], v[21], v[22]);
    r.q_true = Eigen::Quaterniond(v[26], v[23], v[24], v[25]);
    for (int i = 0; i < kCalibParams; ++i) r.calib_err(i) = v[27 + static_cast<std::size_t>(i)];
    for (int i = 0; i < kCalibParams; ++i) r.calib_sigma(i) = v[27 + kCalibParams + static_cast<std::size_t>(i)];
    out.push_back(r);
  }
  return out;
}

}  // namespace coopnav::vio_sim

#include "coopnav/eval/rpe.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coopnav::eval {

namespace {

/// The error of the segment i -> j (the file comment of rpe.hpp) appended to `out`.
void add_segment(const std::vector<Pose3>& truth, const std::vector<Pose3>& est, std::size_t i, std::size_t j,
                 RpeErrors& out) {
  const Eigen::Matrix3d Ri = truth[i].q_G_I.toRotationMatrix(), Rj = truth[j].q_G_I.toRotationMatrix();
  const Eigen::Matrix3d Si = est[i].q_G_I.toRotationMatrix(), Sj = est[j].q_G_I.toRotationMatrix();
  const Eigen::Matrix3d dR_true = Ri.transpose() * Rj;
  const Eigen::Vector3d dp_true = Ri.transpose() * (truth[j].p_G_I - truth[i].p_G_I);
  const Eigen::Matrix3d dR_est = Si.transpose() * Sj;
  const Eigen::Vector3d dp_est = Si.transpose() * (est[j].p_G_I - est[i].p_G_I);
  // E = dT_true^-1 dT_est = (dR_true^T dR_est, dR_true^T (dp_est - dp_true))
  const Eigen::Matrix3d R_E = dR_true.transpose() * dR_est;
  const Eigen::Vector3d t_E = dR_true.transpose() * (dp_est - dp_true);
  // angle = atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2): accurate for small angles too (acos is not)
  const Eigen::Vector3d w(R_E(2, 1) - R_E(1, 2), R_E(0, 2) - R_E(2, 0), R_E(1, 0) - R_E(0, 1));
  const double angle = std::atan2(0.5 * w.norm(), 0.5 * (R_E.trace() - 1.0));
  out.translation.push_back(t_E.norm());
  out.rotation_deg.push_back(angle * 180.0 / 3.14159265358979323846);
}

}  // namespace

RpeErrors relative_pose_error(const std::vector<Pose3>& truth, const std::vector<Pose3>& est, double length) {
  if (truth.size() != est.size()) throw std::invalid_argument("relative_pose_error: truth and estimate sizes differ");
  if (!(length > 0.0)) throw std::invalid_argument("relative_pose_error: segment length must be > 0");
  RpeErrors out;
  out.length = length;
  const std::size_t n = truth.size();
  std::vector<double> dist(n, 0.0);  // distance travelled along the truth up to pose i
  for (std::size_t i = 1; i < n; ++i) dist[i] = dist[i - 1] + (truth[i].p_G_I - truth[i - 1].p_G_I).norm();
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    j = std::max(j, i);
    while (j < n && dist[j] - dist[i] < length) ++j;
    if (j >= n) break;
    add_segment(truth, est, i, j, out);
  }
  return out;
}

RpeErrors relative_pose_error_time(const std::vector<Pose3>& truth, const std::vector<Pose3>& est,
                                    const std::vector<double>& t, double delta_s) {
  if (truth.size() != est.size() || truth.size() != t.size())
    throw std::invalid_argument("relative_pose_error_time: truth, estimate and times sizes differ");
  if (!(delta_s > 0.0)) throw std::invalid_argument("relative_pose_error_time: segment duration must be > 0");
  RpeErrors out;
  out.length = delta_s;
  const std::size_t n = truth.size();
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    j = std::max(j, i);
    while (j < n && t[j] - t[i] < delta_s) ++j;
    if (j >= n) break;
    add_segment(truth, est, i, j, out);
  }
  return out;
}

Stats statistics(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0, sum2 = 0.0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum2 / n);
  s.min = v.front();
  s.max = v.back();
  const std::size_t h = v.size() / 2;
  s.median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  return s;
}

}  // namespace coopnav::eval

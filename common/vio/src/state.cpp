#include "coopnav/vio/state.hpp"

#include <cmath>
#include <stdexcept>

namespace coopnav::vio {

State::State(double t_imu, const ImuState& imu_in, const std::vector<CameraCalib>& cams_in,
             const std::vector<CameraOptions>& options)
    : time(t_imu), imu(imu_in), imu_fej(imu_in), cams(cams_in), options_(options) {
  if (cams.size() != options_.size()) throw std::invalid_argument("State: cams and options differ in length");
  int idx = kImuSize;
  for (const auto& o : options_) {
    dt_idx_.push_back(o.estimate_time_offset ? idx : -1);
    idx += o.estimate_time_offset ? 1 : 0;
    ext_idx_.push_back(o.estimate_extrinsics ? idx : -1);
    idx += o.estimate_extrinsics ? 6 : 0;
    intr_idx_.push_back(o.estimate_intrinsics ? idx : -1);
    idx += o.estimate_intrinsics ? 8 : 0;
  }
  calib_end_ = idx;
  P = Eigen::MatrixXd::Zero(calib_end_, calib_end_);
}

int State::find_clone(double t_cam) const {
  // Clones are few (<= window); a linear search with a tolerance well below the frame period.
  for (int k = 0; k < static_cast<int>(clones.size()); ++k)
    if (std::abs(clones[k].t_cam - t_cam) < 1e-7) return k;
  return -1;
}

void State::boxplus(const Eigen::VectorXd& dx) {
  if (dx.size() != size()) throw std::invalid_argument("State::boxplus: wrong size");
  imu.q_I_G = jpl_retract(imu.q_I_G, dx.segment<3>(kTheta));
  imu.p_G_I += dx.segment<3>(kPos);
  imu.v_G_I += dx.segment<3>(kVel);
  imu.b_g += dx.segment<3>(kBg);
  imu.b_a += dx.segment<3>(kBa);
  for (int c = 0; c < num_cams(); ++c) {
    if (dt_idx_[c] >= 0) cams[c].t_offset += dx(dt_idx_[c]);
    if (ext_idx_[c] >= 0) {
      cams[c].q_C_I = jpl_retract(cams[c].q_C_I, dx.segment<3>(ext_idx_[c]));
      cams[c].p_C_I += dx.segment<3>(ext_idx_[c] + 3);
    }
    if (intr_idx_[c] >= 0) cams[c].zeta += dx.segment<8>(intr_idx_[c]);
  }
  for (int k = 0; k < static_cast<int>(clones.size()); ++k) {
    const int i = clone_index(k);
    clones[k].q_I_G = jpl_retract(clones[k].q_I_G, dx.segment<3>(i));
    clones[k].p_G_I += dx.segment<3>(i + 3);
  }
}

}  // namespace coopnav::vio

// Rotations, camera models, the projection (8)-(9) and its Jacobians, the Givens nullspace projection (18),
// measurement compression and triangulation. Every Jacobian against central differences through the filter's
// retraction (quat.hpp: R = Exp(-dtheta) R_hat).
#include <gtest/gtest.h>

#include "coopnav/models/jacobian_check.hpp"
#include "coopnav/models/random.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/feature.hpp"
#include "coopnav/vio/quat.hpp"
#include "coopnav/vio/state.hpp"
#include "coopnav/vio/updater_msckf.hpp"

using namespace coopnav;
using namespace coopnav::vio;
using models::test_jacobian;

namespace {
JplQuat random_quat(models::Rng& rng) {
  Eigen::Vector3d phi(rng.normal(), rng.normal(), rng.normal());
  return rot_to_jpl(exp_so3(phi));
}
Eigen::Vector3d rand3(models::Rng& rng, double s = 1.0) { return s * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()); }

Intrinsics equidistant_zeta() {
  Intrinsics z;
  z << 190.97, 190.97, 254.93, 256.90, 0.0034823, 0.00071503, -0.0020532, 0.00020293;  // TUM VI cam0
  return z;
}
}  // namespace

TEST(VioQuat, JplConventions) {
  models::Rng rng(11);
  for (int i = 0; i < 20; ++i) {
    const JplQuat q = random_quat(rng), p = random_quat(rng);
    // R(q (x) p) = R(q) R(p)
    EXPECT_LT((jpl_to_rot(jpl_multiply(q, p)) - jpl_to_rot(q) * jpl_to_rot(p)).norm(), 1e-12);
    // round trip
    EXPECT_LT((jpl_to_rot(rot_to_jpl(jpl_to_rot(q))) - jpl_to_rot(q)).norm(), 1e-12);
    // the retraction is Exp(-dtheta) R and jpl_error inverts it
    const Eigen::Vector3d d = rand3(rng, 0.3);
    EXPECT_LT((jpl_to_rot(jpl_retract(q, d)) - exp_so3(-d) * jpl_to_rot(q)).norm(), 1e-12);
    EXPECT_LT((jpl_error(jpl_retract(q, d), q) - d).norm(), 1e-10);
    // small-angle form [dtheta/2; 1] of the paper
    const Eigen::Vector3d small = rand3(rng, 1e-4);
    JplQuat dq;
    dq << 0.5 * small, 1.0;
    EXPECT_LT((jpl_to_rot(jpl_multiply(dq.normalized(), q)) - jpl_to_rot(jpl_retract(q, small))).norm(), 1e-11);
  }
  // TUM (Hamilton of R_G_I) numbers are the JPL q_I_G: check against Eigen.
  const Eigen::Quaterniond h = Eigen::Quaterniond(0.3, -0.5, 0.2, 0.7).normalized();
  const JplQuat q(h.x(), h.y(), h.z(), h.w());
  EXPECT_LT((jpl_to_rot(q) - h.toRotationMatrix().transpose()).norm(), 1e-12);
  // exp/log
  const Eigen::Vector3d phi(0.4, -1.2, 2.0);
  EXPECT_LT((log_so3(exp_so3(phi)) - phi).norm(), 1e-12);
}

class VioCamera : public ::testing::TestWithParam<DistortionModel> {};

TEST_P(VioCamera, DistortionJacobiansAndUndistort) {
  const DistortionModel model = GetParam();
  const Intrinsics zeta = model == DistortionModel::kRadTan ? CameraCalib{}.zeta : equidistant_zeta();
  models::Rng rng(12);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector2d uv(rng.uniform(-0.6, 0.6), rng.uniform(-0.5, 0.5));
    Eigen::Matrix2d J_uv;
    Eigen::Matrix<double, 2, 8> J_z;
    const Eigen::Vector2d px = distort(model, zeta, uv, &J_uv, &J_z);
    auto r1 = test_jacobian("d_z_d_uv", J_uv, [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      return distort(model, zeta, Eigen::Vector2d(x));
    }, uv);
    EXPECT_TRUE(r1.ok(1e-5, 1e-7)) << r1.report;
    auto r2 = test_jacobian("d_z_d_zeta", J_z, [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      return distort(model, Intrinsics(x), uv);
    }, zeta);
    EXPECT_TRUE(r2.ok(1e-5, 1e-7)) << r2.report;
    EXPECT_LT((undistort(model, zeta, px) - uv).norm(), 1e-10);
  }
}
INSTANTIATE_TEST_SUITE_P(Models, VioCamera, ::testing::Values(DistortionModel::kRadTan, DistortionModel::kEquidistant));

TEST_P(VioCamera, ProjectionJacobians) {
  const DistortionModel model = GetParam();
  const Intrinsics zeta = model == DistortionModel::kRadTan ? CameraCalib{}.zeta : equidistant_zeta();
  models::Rng rng(13);
  for (int trial = 0; trial < 5; ++trial) {
    const JplQuat q_I_G = random_quat(rng);
    const Eigen::Vector3d p_G_I = rand3(rng);
    const JplQuat q_C_I = rot_to_jpl(exp_so3(rand3(rng, 0.1)));
    const Eigen::Vector3d p_C_I = rand3(rng, 0.05);
    // a feature 4 m in front of the camera
    const Eigen::Matrix3d R_C_G = jpl_to_rot(q_C_I) * jpl_to_rot(q_I_G);
    const Eigen::Vector3d p_G_C = p_G_I - R_C_G.transpose() * p_C_I;
    const Eigen::Vector3d p_G_f = p_G_C + R_C_G.transpose() * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), 4.0);
    ProjectionJacobians J;
    project(q_I_G, p_G_I, q_C_I, p_C_I, model, zeta, p_G_f, &J);
    auto f_theta_I = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(jpl_retract(q_I_G, d), p_G_I, q_C_I, p_C_I, model, zeta, p_G_f);
    };
    auto f_p_I = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(q_I_G, p_G_I + d, q_C_I, p_C_I, model, zeta, p_G_f);
    };
    auto f_p_f = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(q_I_G, p_G_I, q_C_I, p_C_I, model, zeta, p_G_f + d);
    };
    auto f_theta_C = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(q_I_G, p_G_I, jpl_retract(q_C_I, d), p_C_I, model, zeta, p_G_f);
    };
    auto f_p_C = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(q_I_G, p_G_I, q_C_I, p_C_I + d, model, zeta, p_G_f);
    };
    auto f_zeta = [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
      return project(q_I_G, p_G_I, q_C_I, p_C_I, model, Intrinsics(zeta + d), p_G_f);
    };
    const Eigen::VectorXd z3 = Eigen::VectorXd::Zero(3), z8 = Eigen::VectorXd::Zero(8);
    for (auto r : {test_jacobian("d_z_d_theta_I", J.d_z_d_theta_I, f_theta_I, z3),
                   test_jacobian("d_z_d_p_G_I", J.d_z_d_p_G_I, f_p_I, z3),
                   test_jacobian("d_z_d_p_f", J.d_z_d_p_f, f_p_f, z3),
                   test_jacobian("d_z_d_theta_C_I", J.d_z_d_theta_C_I, f_theta_C, z3),
                   test_jacobian("d_z_d_p_C_I", J.d_z_d_p_C_I, f_p_C, z3),
                   test_jacobian("d_z_d_zeta", J.d_z_d_zeta, f_zeta, z8)}) {
      EXPECT_TRUE(r.ok(1e-4, 1e-7)) << r.report;
    }
  }
}

TEST(VioMsckf, GivensNullspaceProjection) {
  models::Rng rng(14);
  const int m = 7;
  Eigen::MatrixXd H_f(2 * m, 3);
  for (int i = 0; i < H_f.size(); ++i) H_f.data()[i] = rng.normal();
  const Eigen::MatrixXd H_f0 = H_f;
  Eigen::MatrixXd N_t = Eigen::MatrixXd::Identity(2 * m, 2 * m);  // becomes N^T
  Eigen::VectorXd r = Eigen::VectorXd::Zero(2 * m);
  nullspace_project_givens(H_f, N_t, r);
  ASSERT_EQ(N_t.rows(), 2 * m - 3);
  EXPECT_LT((N_t * H_f0).norm(), 1e-12);                                                  // N^T H_f = 0
  EXPECT_LT((N_t * N_t.transpose() - Eigen::MatrixXd::Identity(2 * m - 3, 2 * m - 3)).norm(), 1e-12);  // orthonormal
  EXPECT_LT(H_f.bottomRows(2 * m - 3).norm(), 1e-12);
}

TEST(VioMsckf, CompressionKeepsInformation) {
  models::Rng rng(15);
  Eigen::MatrixXd H(40, 10);
  for (int i = 0; i < H.size(); ++i) H.data()[i] = rng.normal();
  Eigen::VectorXd r(40);
  for (int i = 0; i < 40; ++i) r(i) = rng.normal();
  const Eigen::MatrixXd H0 = H;
  const Eigen::VectorXd r0 = r;
  compress_measurements(H, r);
  ASSERT_EQ(H.rows(), 10);
  EXPECT_LT((H.transpose() * H - H0.transpose() * H0).norm(), 1e-10);  // same information
  EXPECT_LT((H.transpose() * r - H0.transpose() * r0).norm(), 1e-10);  // same information vector
}

TEST(VioFeature, TriangulationRecoversPoint) {
  models::Rng rng(16);
  std::vector<CameraCalib> cams{CameraCalib{}};
  cams[0].q_C_I = rot_to_jpl(exp_so3(Eigen::Vector3d(0.05, -0.02, 0.1)));
  cams[0].p_C_I = Eigen::Vector3d(0.02, -0.06, 0.01);
  State st(0.0, ImuState{}, cams, {CameraOptions{}});
  const Eigen::Vector3d p_f(1.0, 0.5, 6.0);
  FeatureTrack tr;
  tr.id = 1;
  for (int k = 0; k < 6; ++k) {
    Clone c;
    c.t_cam = 0.1 * k;
    c.q_I_G = c.q_I_G_fej = rot_to_jpl(exp_so3(Eigen::Vector3d(0.02 * k, -0.01 * k, 0.03)));
    c.p_G_I = c.p_G_I_fej = Eigen::Vector3d(0.15 * k, 0.05 * k * k, 0.0);
    st.clones.push_back(c);
    tr.obs.push_back(TrackObservation{c.t_cam, 0,
                                      project(c.q_I_G, c.p_G_I, cams[0].q_C_I, cams[0].p_C_I, cams[0].model,
                                              cams[0].zeta, p_f)});
  }
  const auto p = triangulate(st, tr);
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - p_f).norm(), 1e-6);
  // The stacked Jacobian of (17) w.r.t. the feature vs central differences of the residual.
  Eigen::VectorXd r;
  Eigen::MatrixXd H_x, H_f;
  ASSERT_TRUE(feature_linear_system(st, tr, p_f, false, r, H_x, H_f));
  EXPECT_LT(r.norm(), 1e-8);
  auto res = test_jacobian("d_z_d_p_f stacked", H_f, [&](const Eigen::VectorXd& pf) -> Eigen::VectorXd {
    Eigen::VectorXd rr;
    Eigen::MatrixXd a, b;
    feature_linear_system(st, tr, pf, false, rr, a, b);
    return -rr;  // r = z - h: dh = -dr
  }, p_f);
  EXPECT_TRUE(res.ok(1e-4, 1e-7)) << res.report;
  // State Jacobian through State::boxplus (all blocks: clones, extrinsics, intrinsics)
  auto res_x = test_jacobian("d_z_d_x stacked", H_x, [&](const Eigen::VectorXd& dx) -> Eigen::VectorXd {
    State s2 = st;
    s2.boxplus(dx);
    Eigen::VectorXd rr;
    Eigen::MatrixXd a, b;
    feature_linear_system(s2, tr, p_f, false, rr, a, b);
    return -rr;
  }, Eigen::VectorXd::Zero(st.size()));
  EXPECT_TRUE(res_x.ok(1e-4, 1e-7)) << res_x.report;
}

// Eigen -> IDL -> CDR bytes -> IDL -> Eigen round trips for every message type: the vocabulary
// carries matrices exactly (column-major, all 17 digits) and the generated serializers agree.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <random>

#include "coopnav/transport/bus.hpp"
#include "coopnav/transport/dds_types.hpp"
#include "coopnav/protocol/convert.hpp"

using namespace coopnav;
using protocol::to_eigen;
using protocol::to_msg;
using protocol::to_std;

namespace {

std::mt19937_64 rng(20261213);
Eigen::MatrixXd random_matrix(int r, int c) {
  std::normal_distribution<double> n(0.0, 1e3);
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < m.size(); ++i) m.data()[i] = n(rng);
  return m;
}
Eigen::VectorXd random_vector(int n) { return random_matrix(n, 1); }

template <class T>
T through_cdr(const T& in) {
  typename transport::DdsType<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      static_cast<uint32_t>(transport::serialized_size(in) + 64));
  EXPECT_TRUE(type.serialize(const_cast<T*>(&in), &payload));
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

template <class T>
void header(T& m, std::uint32_t sender = 7) {
  m.sender(sender);
  m.seq(123456789012ull);
  m.step(98765);
  m.stamp(1248272263.123456789);
}

template <class T>
void expect_header(const T& a, const T& b) {
  EXPECT_EQ(a.sender(), b.sender());
  EXPECT_EQ(a.seq(), b.seq());
  EXPECT_EQ(a.step(), b.step());
  EXPECT_EQ(a.stamp(), b.stamp());  // bit-exact double
}

void expect_same(const Eigen::MatrixXd& a, const msg::Matrix& b) {
  const Eigen::MatrixXd back = to_eigen(b);
  ASSERT_EQ(a.rows(), back.rows());
  ASSERT_EQ(a.cols(), back.cols());
  EXPECT_EQ((a - back).cwiseAbs().maxCoeff(), 0.0);
}
void expect_same(const Eigen::VectorXd& a, const std::vector<double>& b) {
  ASSERT_EQ(static_cast<std::size_t>(a.size()), b.size());
  EXPECT_EQ((a - to_eigen(b)).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace

TEST(ConvertTest, MatrixIsColumnMajorAndExact) {
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  const msg::Matrix x = to_msg(m);
  EXPECT_EQ(x.rows(), 2u);
  EXPECT_EQ(x.cols(), 3u);
  EXPECT_EQ(x.data(), (std::vector<double>{1, 4, 2, 5, 3, 6}));
  EXPECT_EQ(to_eigen(x), m);
  const Eigen::MatrixXd tiny = Eigen::MatrixXd::Constant(1, 1, 4.9406564584124654e-324);
  EXPECT_EQ(to_eigen(to_msg(tiny))(0, 0), tiny(0, 0));
}

TEST(ConvertTest, MalformedMatrixThrowsWithSizes) {
  msg::Matrix x;
  x.rows(3);
  x.cols(3);
  x.data().resize(8);
  EXPECT_FALSE(protocol::well_formed(x));
  try {
    (void)to_eigen(x);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("3x3 carries 8 values"), std::string::npos) << e.what();
  }
}

TEST(RoundTrip, Odometry) {
  msg::Odometry m;
  header(m);
  const auto u = random_vector(2);
  const auto Q = random_matrix(2, 2);
  m.dt(0.1);
  m.u(to_std(u));
  m.Q(to_msg(Q));
  const auto r = through_cdr(m);
  expect_header(m, r);
  EXPECT_EQ(r.dt(), 0.1);
  expect_same(u, r.u());
  expect_same(Q, r.Q());
}

TEST(RoundTrip, MeasurementAndSet) {
  msg::Measurement z;
  header(z);
  const auto zz = random_vector(2);
  const auto R = random_matrix(2, 2);
  const auto lp = random_vector(2);
  const auto lc = random_matrix(2, 2);
  z.kind(msg::KNOWN_LANDMARK);
  z.target(11);
  z.z(to_std(zz));
  z.R(to_msg(R));
  z.landmark_position(to_std(lp));
  z.landmark_covariance(to_msg(lc));
  const auto r = through_cdr(z);
  expect_header(z, r);
  EXPECT_EQ(r.kind(), msg::KNOWN_LANDMARK);
  EXPECT_EQ(r.target(), 11u);
  expect_same(zz, r.z());
  expect_same(R, r.R());
  expect_same(lp, r.landmark_position());
  expect_same(lc, r.landmark_covariance());

  msg::MeasurementSet set;
  header(set);
  set.measurements({z, z});
  const auto rs = through_cdr(set);
  ASSERT_EQ(rs.measurements().size(), 2u);
  expect_same(R, rs.measurements()[1].R());
}

TEST(RoundTrip, EstimateAndJoint) {
  msg::Estimate e;
  header(e, 0);
  e.robot(3);
  const auto x = random_vector(3);
  const auto P = random_matrix(3, 3);
  e.x(to_std(x));
  e.P(to_msg(P));
  const auto r = through_cdr(e);
  expect_header(e, r);
  EXPECT_EQ(r.robot(), 3u);
  expect_same(x, r.x());
  expect_same(P, r.P());

  msg::JointEstimate j;
  header(j, 0);
  j.robots({1, 2, 3});
  j.state_sizes({3, 3, 3});
  const auto xj = random_vector(9);
  const auto Pj = random_matrix(9, 9);
  j.x(to_std(xj));
  j.P(to_msg(Pj));
  const auto rj = through_cdr(j);
  EXPECT_EQ(rj.robots(), j.robots());
  expect_same(xj, rj.x());
  expect_same(Pj, rj.P());
}

TEST(RoundTrip, LandmarkRequestAndMessage) {
  msg::LandmarkRequest q;
  header(q);
  q.landmark_robot(2);
  q.request_id(42);
  const auto rq = through_cdr(q);
  expect_header(q, rq);
  EXPECT_EQ(rq.landmark_robot(), 2u);
  EXPECT_EQ(rq.request_id(), 42u);

  msg::LandmarkMessage l;
  header(l, 2);
  l.master(7);
  l.request_id(42);
  const auto x = random_vector(3);
  const auto Phi = random_matrix(3, 3);
  const auto P = random_matrix(3, 3);
  const auto Pi1 = random_matrix(3, 3), Pi4 = random_matrix(3, 5);
  l.x(to_std(x));
  l.Phi(to_msg(Phi));
  l.P(to_msg(P));
  l.pi_ids({1, 4});
  l.Pi({to_msg(Pi1), to_msg(Pi4)});
  const auto r = through_cdr(l);
  expect_header(l, r);
  EXPECT_EQ(r.master(), 7u);
  expect_same(x, r.x());
  expect_same(Phi, r.Phi());
  expect_same(P, r.P());
  EXPECT_EQ(r.pi_ids(), (std::vector<uint32_t>{1, 4}));
  expect_same(Pi4, r.Pi()[1]);
}

TEST(RoundTrip, UpdateMessages) {
  msg::UpdateMessage u;
  header(u);
  u.landmark_robot(2);
  u.order(3);
  const auto rb = random_vector(3);
  const auto Ga = random_matrix(3, 3), Gb = random_matrix(3, 3), Ha = random_matrix(3, 3), Hb = random_matrix(3, 3);
  u.r_bar(to_std(rb));
  u.Gamma_a(to_msg(Ga));
  u.Gamma_b(to_msg(Gb));
  u.PhiT_HT_Sinv_a(to_msg(Ha));
  u.PhiT_HT_Sinv_b(to_msg(Hb));
  const auto r = through_cdr(u);
  expect_header(u, r);
  EXPECT_EQ(r.order(), 3u);
  expect_same(rb, r.r_bar());
  expect_same(Ga, r.Gamma_a());
  expect_same(Gb, r.Gamma_b());
  expect_same(Ha, r.PhiT_HT_Sinv_a());
  expect_same(Hb, r.PhiT_HT_Sinv_b());

  msg::UpdateMessageAlt a;
  header(a);
  a.landmark_robot(2);
  a.r_bar(to_std(rb));
  a.gamma_ids({1, 2, 3});
  a.Gamma({to_msg(Ga), to_msg(Gb), to_msg(Ha)});
  const auto ra = through_cdr(a);
  EXPECT_EQ(ra.gamma_ids(), a.gamma_ids());
  expect_same(Ha, ra.Gamma()[2]);
}

TEST(RoundTrip, CiAndHeartbeat) {
  msg::CiMessage c;
  header(c);
  c.target(2);
  c.kind(msg::DIRECT_UPDATE);
  c.omega(0.37);
  const auto x = random_vector(3);
  const auto P = random_matrix(3, 3);
  c.x(to_std(x));
  c.P(to_msg(P));
  const auto r = through_cdr(c);
  expect_header(c, r);
  EXPECT_EQ(r.kind(), msg::DIRECT_UPDATE);
  EXPECT_EQ(r.omega(), 0.37);
  expect_same(x, r.x());
  expect_same(P, r.P());

  msg::Heartbeat h;
  header(h);
  h.role(msg::FUSION_CENTER);
  h.done(true);
  const auto rh = through_cdr(h);
  expect_header(h, rh);
  EXPECT_EQ(rh.role(), msg::FUSION_CENTER);
  EXPECT_TRUE(rh.done());
}

TEST(RoundTrip, VioMessages) {
  msg::FeatureFrame f;
  header(f);
  msg::FeatureObservation o;
  o.feature_id(1ull << 40);
  o.camera(1);
  o.u(321.25);
  o.v(-0.5);
  o.descriptor(std::vector<uint8_t>(32, 0xAB));
  f.features({o, o});
  const auto rf = through_cdr(f);
  expect_header(f, rf);
  ASSERT_EQ(rf.features().size(), 2u);
  EXPECT_EQ(rf.features()[1].feature_id(), 1ull << 40);
  EXPECT_EQ(rf.features()[1].u(), 321.25);
  EXPECT_EQ(rf.features()[1].descriptor(), o.descriptor());

  msg::FeatureRequest q;
  header(q);
  msg::FeatureAsk ask;
  ask.target(3);
  ask.feature_id(1ull << 40);
  ask.stamps({0.1, 0.2});
  q.asks({ask});
  const auto rq = through_cdr(q);
  ASSERT_EQ(rq.asks().size(), 1u);
  EXPECT_EQ(rq.asks()[0].target(), 3u);
  EXPECT_EQ(rq.asks()[0].feature_id(), 1ull << 40);
  EXPECT_EQ(rq.asks()[0].stamps(), ask.stamps());

  msg::CloneWindow w;
  header(w);
  const auto imu = random_vector(16), poses = random_vector(14), cal = random_vector(5);
  const auto P = random_matrix(27, 27);
  w.imu_state(to_std(imu));
  w.clone_stamps({1.0, 1.1});
  w.clone_poses(to_std(poses));
  w.calibration(to_std(cal));
  w.P(to_msg(P));
  const auto rw = through_cdr(w);
  expect_same(imu, rw.imu_state());
  expect_same(poses, rw.clone_poses());
  expect_same(P, rw.P());

  msg::CecVioState s;
  header(s);
  s.window(w);
  const auto sigma = random_matrix(27, 27);
  s.factor_ids({2});
  s.sigma({to_msg(sigma)});
  const auto rs = through_cdr(s);
  expect_same(P, rs.window().P());
  expect_same(sigma, rs.sigma()[0]);

  msg::CecVioCorrection cc;
  header(cc);
  cc.target(2);
  cc.window(w);
  cc.factor_ids({1});
  cc.sigma({to_msg(sigma)});
  const auto rcc = through_cdr(cc);
  EXPECT_EQ(rcc.target(), 2u);
  expect_same(sigma, rcc.sigma()[0]);

  msg::NeighbourReply nr;
  header(nr);
  nr.requester(1);
  msg::ReplyCamera cam;
  const auto cam_cal = random_vector(16);
  cam.calibration(to_std(cam_cal));
  cam.model(1);
  cam.estimate_intrinsics(true);
  nr.cameras({cam});
  const auto stamps = random_vector(2), cp = random_vector(14);
  nr.clone_stamps(to_std(stamps));
  nr.clone_poses(to_std(cp));
  msg::ReplyTrack tr;
  tr.feature_id(99);
  const auto uv = random_vector(4);
  tr.stamps(to_std(stamps));
  tr.cameras({0, 0});
  tr.uv(to_std(uv));
  nr.tracks({tr});
  const auto Pr = random_matrix(26, 26);
  nr.P(to_msg(Pr));
  const auto rnr = through_cdr(nr);
  expect_same(cam_cal, rnr.cameras()[0].calibration());
  EXPECT_EQ(rnr.cameras()[0].model(), 1);
  expect_same(cp, rnr.clone_poses());
  expect_same(uv, rnr.tracks()[0].uv());
  EXPECT_EQ(rnr.tracks()[0].feature_id(), 99u);
  expect_same(Pr, rnr.P());
}

TEST(RoundTrip, GraphMessages) {
  msg::NavigationBroadcast nb;
  header(nb);
  const auto zeta = random_vector(15);
  const auto P = random_matrix(15, 15);
  nb.zeta(to_std(zeta));
  nb.P(to_msg(P));
  const auto rnb = through_cdr(nb);
  expect_same(zeta, rnb.zeta());
  expect_same(P, rnb.P());

  msg::InformationSet is;
  header(is);
  is.requester(1);
  is.zeta(to_std(zeta));
  const auto y = random_vector(4);
  is.y(to_std(y));
  is.P(to_msg(P));
  is.Phi_alpha_beta(to_msg(P));
  is.Q_beta_gamma(to_msg(P));
  const auto ris = through_cdr(is);
  expect_same(y, ris.y());
  expect_same(P, ris.Phi_alpha_beta());
  expect_same(P, ris.Q_beta_gamma());

  msg::GraphUpdate g;
  header(g);
  msg::UpdateParticipant p;
  p.robot(2);
  p.t(12.5);
  const auto H = random_matrix(2, 15);
  p.H(to_msg(H));
  p.P(to_msg(P));
  g.participants({p, p, p});
  const auto K = random_matrix(15, 2);
  g.K_q(to_msg(K));
  msg::CrossCovariance x;
  x.i(0);
  x.j(2);
  x.P_ij(to_msg(P));
  g.cross_covariances({x});
  const auto rg = through_cdr(g);
  ASSERT_EQ(rg.participants().size(), 3u);
  expect_same(H, rg.participants()[2].H());
  expect_same(K, rg.K_q());
  expect_same(P, rg.cross_covariances()[0].P_ij());
}

TEST(RoundTrip, EveryTypeHasATopicAndSerializes) {
  std::size_t n = 0;
  transport::for_each_message_type([&](auto sample) {
    using T = decltype(sample);
    const auto& info = transport::topic_info<T>();
    EXPECT_EQ(info.name.substr(0, 8), "coopnav/");
    (void)through_cdr(sample);
    ++n;
  });
  EXPECT_EQ(n, 23u);
}

// The graph method's update broadcast on the wire (idl/Graph.idl): a copy that applies the decoded broadcast ends
// bit-for-bit equal to the sender's (digest), a malformed broadcast is refused naming what is wrong, and the bytes
// per update follow Table 1's (N + r^2) O(n^2): r participants' matrices plus r(r - 1) cross-covariances.
#include <gtest/gtest.h>

#include "coopnav/protocol/graph_convert.hpp"
#include "coopnav/transport/messages.hpp"

using namespace coopnav;
using Eigen::MatrixXd;

namespace {

// Robots 0..r-1 with P0 = I, Phi = I + 0.01 (i + 1), Q = 0.01 I per unit time; robot 0 is updated at t = 3 with
// the others' information sets at t = 2 (and robot 1's at t = 1 too when `three_view`).
struct Fixture {
  Fixture(int r, int n, bool three_view) : sender(n), receiver(n) {
    for (int i = 0; i < r; ++i) {
      sender.add_thread(i, 0.0, MatrixXd::Identity(n, n));
      receiver.add_thread(i, 0.0, MatrixXd::Identity(n, n));
    }
    auto set = [&](graph::CooperativeGraph& placed, int i, double t) {
      const graph::ThreadLocation loc = placed.locate(i, t);
      graph::InformationSetMsg s;
      s.robot = i;
      s.t = t;
      s.t_alpha = placed.time(loc.alpha);
      const double dt = t - s.t_alpha;
      s.from_alpha = {MatrixXd::Identity(n, n) * (1.0 + 0.01 * (i + 1) * dt), 0.01 * dt * MatrixXd::Identity(n, n)};
      s.P = s.from_alpha.Phi * placed.covariance(loc.alpha) * s.from_alpha.Phi.transpose() + s.from_alpha.Q;
      if (loc.gamma) {
        s.t_gamma = placed.time(*loc.gamma);
        const double dg = *s.t_gamma - t;
        s.to_gamma = graph::Transition{MatrixXd::Identity(n, n) * (1.0 + 0.01 * (i + 1) * dg), 0.01 * dg * MatrixXd::Identity(n, n)};
      }
      placed.add_information_set(i, t, s.P, s.from_alpha, s.to_gamma);
      return s;
    };
    graph::CooperativeGraph placed = sender;
    std::vector<graph::ParticipantMsg> parts;
    auto add = [&](int i, double t) {
      const MatrixXd H = MatrixXd::Ones(2, n) * (0.1 * (i + 1)) + MatrixXd::Identity(2, n);
      parts.push_back({set(placed, i, t), H, MatrixXd::Identity(2, 2), 0.5 * MatrixXd::Identity(2, 2)});
    };
    add(0, 3.0);
    for (int i = 1; i < r; ++i) add(i, 2.0);
    if (three_view) add(1, 1.0);
    update = graph::perform_update(sender, parts);
  }
  graph::CooperativeGraph sender, receiver;
  graph::GraphUpdateMsg update;
};

}  // namespace

TEST(GraphConvert, DecodedBroadcastKeepsTheCopiesIdentical) {
  Fixture f(3, 15, true);
  const msg::GraphUpdate wire = protocol::to_msg(f.update, 0);
  graph::apply_update(f.receiver, protocol::from_msg(wire));
  EXPECT_EQ(f.receiver.digest(), f.sender.digest());
}

TEST(GraphConvert, MalformedBroadcastIsRefused) {
  Fixture f(2, 3, false);
  const msg::GraphUpdate good = protocol::to_msg(f.update, 0);
  auto refused = [](const msg::GraphUpdate& w, const std::string& needle) {
    try {
      protocol::from_msg(w);
      ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  msg::GraphUpdate w = good;
  w.participants()[1].H().data().pop_back();
  refused(w, "participant 1 H");
  w = good;
  w.cross_covariances()[0].j(5);
  refused(w, "is not a pair");
  w = good;
  w.cross_covariances().pop_back();
  refused(w, "is missing");
  w = good;
  w.cross_covariances().push_back(w.cross_covariances()[0]);
  refused(w, "given twice");
  w = good;
  w.K_q().rows(7);
  refused(w, "K_q");
}

// Table 1: the broadcast holds each participant's H, D, R, P and the relations alpha -> beta -> gamma (O(n^2) each),
// the gain, and r(r - 1) cross-covariances of n x n: (N + r^2) O(n^2) bytes.
TEST(GraphConvert, BytesPerUpdateFollowTable1) {
  const int n = 15;
  for (int r = 2; r <= 5; ++r) {
    Fixture f(r, n, false);
    const std::size_t bytes = transport::serialized_size(protocol::to_msg(f.update, 0));
    const std::size_t cross = static_cast<std::size_t>(r * (r - 1)) * n * n * 8;
    std::size_t matrices = 0;
    for (const auto& p : f.update.participants) {
      matrices += 8 * static_cast<std::size_t>(p.H.size() + p.D.size() + p.R.size() + p.set.P.size() + p.set.from_alpha.Phi.size() +
                                               p.set.from_alpha.Q.size());
      if (p.set.to_gamma) matrices += 8 * static_cast<std::size_t>(p.set.to_gamma->Phi.size() + p.set.to_gamma->Q.size());
    }
    matrices += 8 * static_cast<std::size_t>(f.update.K.size());
    std::printf("r = %d, n = %d: %zu bytes per update (cross-covariances %zu, other matrices %zu, framing %zu)\n", r, n, bytes,
                cross, matrices, bytes - cross - matrices);
    EXPECT_GE(bytes, cross + matrices);
    EXPECT_LE(bytes, cross + matrices + 64 + 128 * static_cast<std::size_t>(r * r));  // sizes, indices, alignment
  }
}

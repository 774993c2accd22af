// CrossMatcher (frontend/cross_matcher.hpp): two robots' views of one synthetic 3D scene (synthetic_scene.hpp) with
// a known relative pose, roll between them, distorted cameras; every match is checked against the projection of the
// 3D point seen at its pixel in A into B. Descriptor matching on hand-made bit patterns; descriptors as bytes.
#include <gtest/gtest.h>

#include <bitset>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>

#include "coopnav/frontend/cross_matcher.hpp"
#include "synthetic_scene.hpp"

using namespace coopnav;
using namespace coopnav::frontend;

TEST(CrossMatcher, MatchesTwoRobotsViewsWithKnownGeometry) {
  const test::CvCamera cam = test::euroc_like_camera();
  const test::Pose A;
  test::Pose B;  // 0.5 m to the side and 0.2 m forward, yawed towards the scene centre, rolled 12 deg
  B.R_W_C = (Eigen::AngleAxisd(-4.0 * M_PI / 180, Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(12.0 * M_PI / 180, Eigen::Vector3d::UnitZ()))
                .toRotationMatrix();
  B.p_W_C = Eigen::Vector3d(0.5, -0.05, 0.2);
  const test::Scene scene(cam, A, 100, 3.0, 8.0, 0.25, 17);
  const cv::Mat ia = scene.render(A), ib = scene.render(B);

  // Each robot's own tracker (ids from distinct ranges), first frame.
  TrackerOptions oa, ob;
  ob.first_id = 1'000'000;
  FeatureTracker ta(cam.coopnav(), oa), tb(cam.coopnav(), ob);
  const FrameTracks fa = ta.track(ia), fb = tb.track(ib);
  std::map<std::uint64_t, Eigen::Vector2d> pa, pb;
  for (const auto& t : fa.features) pa[t.id] = t.pixel;
  for (const auto& t : fb.features) pb[t.id] = t.pixel;

  const CrossMatcher matcher;
  const CrossMatches m = matcher.match_images(ia, cam.coopnav(), fa.features, ib, cam.coopnav(), fb.features);
  int correct = 0;
  for (const auto& c : m.matches) {
    ASSERT_TRUE(pa.count(c.id_a));
    ASSERT_TRUE(pb.count(c.id_b));
    const auto hit = scene.point_at(A, pa[c.id_a]);
    if (!hit) continue;
    const auto truth = scene.project(B, hit->X);
    if (truth && (*truth - pb[c.id_b]).norm() < 2.0) ++correct;
  }
  const double precision = m.matches.empty() ? 0.0 : static_cast<double>(correct) / m.matches.size();
  EXPECT_GE(m.matches.size(), 40u) << "candidates " << m.candidates;
  EXPECT_GE(precision, 0.95) << correct << " of " << m.matches.size();
  std::printf("synthetic two-robot views: %d descriptor candidates, %zu matches after RANSAC, %d correct (%.1f %%)\n",
              m.candidates, m.matches.size(), correct, 100 * precision);

  // The descriptors as bytes (what would travel in a message) match to the same result.
  const FeatureSet sa = matcher.describe(ia, cam.coopnav(), fa.features);
  const FeatureSet sb = matcher.describe(ib, cam.coopnav(), fb.features);
  std::vector<std::uint8_t> wire(sb.size() * 32);
  for (std::size_t k = 0; k < sb.size(); ++k) std::memcpy(&wire[32 * k], sb.descriptors[k].data(), 32);
  FeatureSet rb = sb;
  rb.descriptors.assign(sb.size(), OrbDescriptor{});
  for (std::size_t k = 0; k < sb.size(); ++k) std::memcpy(rb.descriptors[k].data(), &wire[32 * k], 32);
  const CrossMatches m2 = matcher.match(sa, rb);
  ASSERT_EQ(m2.matches.size(), m.matches.size());
  for (std::size_t k = 0; k < m.matches.size(); ++k) {
    EXPECT_EQ(m2.matches[k].id_a, m.matches[k].id_a);
    EXPECT_EQ(m2.matches[k].id_b, m.matches[k].id_b);
  }
  // A set against a scene it does not see: (almost) nothing survives.
  const test::Scene other(cam, A, 100, 3.0, 8.0, 0.25, 99);
  const cv::Mat io = other.render(A);
  FeatureTracker to(cam.coopnav());
  const CrossMatches none = matcher.match_images(ia, cam.coopnav(), fa.features, io, cam.coopnav(), to.track(io).features);
  EXPECT_LE(none.matches.size(), 8u) << "candidates " << none.candidates;
}

TEST(CrossMatcher, DescriptorMatchingRatioTestAndCrossCheck) {
  std::mt19937 rng(4);
  auto random_desc = [&] {
    OrbDescriptor d;
    for (auto& b : d) b = static_cast<std::uint8_t>(rng() & 0xff);
    return d;
  };
  auto flip = [&](OrbDescriptor d, int bits) {
    std::vector<int> idx(256);
    std::iota(idx.begin(), idx.end(), 0);
    std::shuffle(idx.begin(), idx.end(), rng);
    for (int k = 0; k < bits; ++k) d[static_cast<std::size_t>(idx[k] / 8)] ^= static_cast<std::uint8_t>(1u << (idx[k] % 8));
    return d;
  };
  // b: 30 random descriptors; a[k] = b[perm[k]] with 10 bits flipped; a[30] is ambiguous (between b[0] and b[1]:
  // 128 bits of each), a[31] is random (no counterpart).
  std::vector<OrbDescriptor> b;
  for (int k = 0; k < 30; ++k) b.push_back(random_desc());
  std::vector<int> perm(30);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<OrbDescriptor> a;
  for (int k = 0; k < 30; ++k) a.push_back(flip(b[static_cast<std::size_t>(perm[static_cast<std::size_t>(k)])], 10));
  OrbDescriptor amb;
  for (int q = 0; q < 32; ++q) amb[static_cast<std::size_t>(q)] = q < 16 ? b[0][static_cast<std::size_t>(q)] : b[1][static_cast<std::size_t>(q)];
  a.push_back(amb);
  a.push_back(random_desc());
  const auto pairs = match_descriptors(a, b, MatcherOptions{});
  ASSERT_EQ(pairs.size(), 30u);
  for (const auto& [i, j] : pairs) {
    ASSERT_LT(i, 30) << "the ambiguous or the random descriptor was matched";
    EXPECT_EQ(j, perm[static_cast<std::size_t>(i)]);
  }
  EXPECT_TRUE(match_descriptors({}, b, MatcherOptions{}).empty());
}

TEST(CrossMatcher, BadInputIsRejectedByName) {
  const test::CvCamera cam = test::euroc_like_camera();
  const CrossMatcher matcher;
  Camera c = cam.coopnav();
  c.zeta[4] = std::numeric_limits<double>::infinity();
  try {
    matcher.describe(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), c, {});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsic d0 is not finite"), std::string::npos) << e.what();
  }
  try {
    matcher.describe(cv::Mat(), cam.coopnav(), {});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CrossMatcher::describe: empty image"), std::string::npos) << e.what();
  }
  FeatureSet s;
  s.ids = {1, 2};
  s.descriptors.resize(1);
  s.normalized.resize(2);
  EXPECT_THROW(matcher.match(s, s), std::invalid_argument);
  MatcherOptions o;
  o.ratio = 1.5f;
  EXPECT_THROW(CrossMatcher{o}, std::invalid_argument);
}

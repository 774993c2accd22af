// canonical_less: the global order (step, observer, kind, target) all estimators use.
#include <gtest/gtest.h>

#include <algorithm>

#include "coopnav/models/random.hpp"
#include "coopnav/models/sensor_data.hpp"

using namespace coopnav::models;

TEST(SensorData, CanonicalOrderIsObserverKindTarget) {
  auto m = [](long step, int obs, MeasurementKind k, int tgt) {
    MeasurementSample s;
    s.step = step;
    s.observer = obs;
    s.kind = k;
    s.target = tgt;
    return s;
  };
  std::vector<MeasurementSample> v = {
      m(1, 3, MeasurementKind::RelativePose, 1), m(1, 1, MeasurementKind::AbsolutePosition, -1),
      m(1, 1, MeasurementKind::RelativePose, 3), m(1, 1, MeasurementKind::RelativePose, 2),
      m(0, 9, MeasurementKind::KnownLandmark, 100), m(1, 1, MeasurementKind::Range, 2)};
  // Shuffle deterministically, sort, and compare with the order written by hand.
  Rng rng(3);
  for (std::size_t i = v.size() - 1; i > 0; --i) std::swap(v[i], v[rng.index(i + 1)]);
  std::sort(v.begin(), v.end(), canonical_less);
  const std::vector<std::tuple<long, int, MeasurementKind, int>> expected = {
      {0, 9, MeasurementKind::KnownLandmark, 100}, {1, 1, MeasurementKind::RelativePose, 2},
      {1, 1, MeasurementKind::RelativePose, 3},    {1, 1, MeasurementKind::Range, 2},
      {1, 1, MeasurementKind::AbsolutePosition, -1}, {1, 3, MeasurementKind::RelativePose, 1}};
  ASSERT_EQ(v.size(), expected.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(std::make_tuple(v[i].step, v[i].observer, v[i].kind, v[i].target), expected[i]) << i;
  }
  EXPECT_FALSE(canonical_less(v[0], v[0]));  // strict
}

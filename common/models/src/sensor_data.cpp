#include "coopnav/models/sensor_data.hpp"

#include <tuple>

namespace coopnav::models {

bool canonical_less(const MeasurementSample& a, const MeasurementSample& b) {
  return std::make_tuple(a.step, a.observer, static_cast<int>(a.kind), a.target) <
         std::make_tuple(b.step, b.observer, static_cast<int>(b.kind), b.target);
}

}  // namespace coopnav::models

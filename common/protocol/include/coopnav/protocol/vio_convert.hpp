// The wire form of a robot's MSCKF state (vio/state.hpp) and of its CEC-VIO cross-covariance factors
// (vio/cross_factors.hpp): msg::CloneWindow, and the factor_ids / sigma pairs of msg::CecVioState and
// msg::CecVioCorrection (idl/Vio.idl). CDR carries doubles exactly, so a state that travels is the same state.
// The layout of the state (which calibration blocks are estimated, the cameras' models and image sizes) is fixed
// for a run and known to both ends from the scenario; only the values travel.
#pragma once

#include <map>

#include "Vio.h"
#include "coopnav/vio/cross_factors.hpp"
#include "coopnav/vio/state.hpp"

namespace coopnav::protocol {

/// The state's values and covariance (header fields of the window left zero; `stamp` = the IMU time).
msg::CloneWindow to_msg(const vio::State& state);
/// `layout` with the window's values: the same cameras and options, the window's IMU state, calibration and
/// clones, and its P. std::invalid_argument naming what does not fit the layout (number of cameras, P's size,
/// non-finite values, clone stamps not increasing); `layout` itself is not changed.
vio::State from_msg(const msg::CloneWindow& window, const vio::State& layout);

/// Robot i's factors sigma_ij as (j, sigma_ij) pairs, ascending j.
void to_msg(const vio::CrossFactors& factors, std::vector<uint32_t>& ids, std::vector<msg::Matrix>& sigma);
/// Factors of a robot whose state has `rows` entries. std::invalid_argument for a factor with other rows,
/// a non-finite entry, a robot listed twice, or ids and sigma of different lengths.
vio::CrossFactors factors_from_msg(const std::vector<uint32_t>& ids, const std::vector<msg::Matrix>& sigma, int rows);

}  // namespace coopnav::protocol

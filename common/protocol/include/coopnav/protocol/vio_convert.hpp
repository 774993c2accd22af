// The wire form of a robot's MSCKF state (vio/state.hpp) and of its CEC-VIO cross-covariance factors
// (vio/cross_factors.hpp): msg::CloneWindow, and the factor_ids / sigma pairs of msg::CecVioState and
// msg::CecVioCorrection (idl/Vio.idl). CDR carries doubles exactly, so a state that travels is the same state.
// The layout of the state (which calibration blocks are estimated, the cameras' models and image sizes) is fixed
// for a run and known to both ends from the scenario; only the values travel.
#pragma once

#include <map>

#include "Vio.h"
#include "coopnav/vio/cross_factors.hpp"
#include "coopnav/vio/disc_vio.hpp"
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

/// An image's observations (id, camera, u, v) as a FeatureFrame, `stamp` its camera time (other fields left zero).
msg::FeatureFrame to_msg(const vio::CameraFrame& image);

/// DISC-VIO: a neighbour's reply on the wire (header fields and requester left zero) and back. reply_from_msg
/// checks only the wire form (sizes, finite values, a known model; std::invalid_argument naming what): the
/// reply's meaning is vio::validate_reply's.
msg::NeighbourReply to_msg(const vio::NeighbourReply& reply);
vio::NeighbourReply reply_from_msg(const msg::NeighbourReply& m);

/// DISC-VIO: the requests of one image, grouped by target robot (ascending), and back.
msg::FeatureRequest to_msg(const std::map<int, std::vector<vio::FeatureRequest>>& asks);
std::map<int, std::vector<vio::FeatureRequest>> requests_from_msg(const msg::FeatureRequest& m);

}  // namespace coopnav::protocol

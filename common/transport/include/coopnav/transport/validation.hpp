// The one validation layer between the Bus and any estimator (issue: "a malformed message gets a
// clear error naming what was wrong; the estimator state is untouched; a process never crashes on
// what it receives"). Every received sample passes MessageValidator::check before a callback sees it:
// dimensions, finite numbers, known robot ids, strictly increasing sequence per (topic, sender),
// where seq = (incarnation << 32) | counter: the incarnation is the sender's process start (Unix seconds,
// strictly increasing over restarts, 0 in-process) and the counter starts at 1. A higher incarnation is
// accepted with its counter starting again (a restarted robot); an older one is a replay; an incarnation
// ahead of the receiver's clock by more than max_incarnation_ahead_s is a far-future sequence.
// sane step and time stamp, bounded sizes. A rejected sample is counted by reason, logged with
// its details, and dropped.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <vector>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "coopnav/transport/bus.hpp"

namespace coopnav::transport {

/// What the validator knows about the team: robots, their state and input sizes, landmarks.
struct TeamDescription {
  std::map<std::uint32_t, int> state_dims;  ///< robot id -> n^i
  std::map<std::uint32_t, int> input_dims;  ///< robot id -> size of u (defaults to 2 when absent)
  std::map<std::uint32_t, bool> landmarks;  ///< known landmark ids (value unused)
  std::uint32_t fusion_center_id = 0;       ///< sender id of the fusion center (not a robot)
  std::uint32_t tool_id_base = 1000;        ///< senders >= this are tools (monitor, fault injector)

  bool is_robot(std::uint32_t id) const { return state_dims.count(id) > 0; }
  int state_dim(std::uint32_t id) const { return state_dims.at(id); }
  int input_dim(std::uint32_t id) const;
};

struct ValidationLimits {
  long long max_steps_behind = 2000;     ///< older than current - this: "stale step"
  long long max_steps_ahead = 2000;      ///< newer than current + this: "future step"
  std::uint64_t max_sequence_jump = 1000000;  ///< seq > last + this: "future sequence"
  std::size_t max_sequence_length = 1u << 20;  ///< longer sequences: "oversized"
  double max_abs_stamp = 1e11;           ///< |stamp| beyond this (s): "bad time"
  long long max_incarnation_ahead_s = 600;  ///< incarnation (Unix s) beyond clock + this: "future sequence"
};

/// Categories of rejection (the counters' keys).
namespace reject {
inline constexpr const char* kOversized = "oversized";
inline constexpr const char* kWrongSize = "wrong_size";
inline constexpr const char* kNotFinite = "not_finite";
inline constexpr const char* kUnknownRobot = "unknown_robot";
inline constexpr const char* kReplayedSequence = "replayed_sequence";
inline constexpr const char* kFutureSequence = "future_sequence";
inline constexpr const char* kStaleStep = "stale_step";
inline constexpr const char* kFutureStep = "future_step";
inline constexpr const char* kBadTime = "bad_time";
inline constexpr const char* kBadValue = "bad_value";
}  // namespace reject

struct Rejection {
  std::string category;  ///< one of reject::k*
  std::string detail;    ///< human-readable: what was wrong, with the offending values
};

class MessageValidator {
public:
  MessageValidator(TeamDescription team, ValidationLimits limits = {});

  /// The receiver's current step, for stale / future step checks (unset: not checked).
  void set_current_step(long long step) { current_step_ = step; }
  /// No stale / future step checks until the next set_current_step (an agent waiting to rejoin).
  void clear_current_step() { current_step_.reset(); }

  /// Checks a sample; on success records its sequence number. Never throws.
  template <class T>
  std::optional<Rejection> check(const T& sample) {
    return check_erased(topic_info<T>().name, sample.sender(), sample.seq(), sample.step(),
                        sample.stamp(), [&] { return check_body(sample); });
  }

  /// Wraps a callback so that it only sees valid samples; rejections are counted and logged.
  template <class T>
  std::function<void(const T&)> guard(std::function<void(const T&)> callback) {
    return [this, cb = std::move(callback)](const T& sample) {
      if (auto r = check(sample)) {
        record(topic_info<T>().name, *r);
        return;
      }
      ++accepted_;
      cb(sample);
    };
  }

  /// Subscribes `callback` on `bus` behind this validator. Several callbacks of one topic share one
  /// bus subscription, so each sample is checked (and its sequence number recorded) exactly once.
  template <class T>
  void subscribe(Bus& bus, std::function<void(const T&)> callback) {
    const auto key = std::make_pair(static_cast<const void*>(&bus), std::string(topic_info<T>().name));
    auto it = fanout_.find(key);
    if (it == fanout_.end()) {
      auto list = std::make_shared<std::vector<std::function<void(const void*)>>>();
      it = fanout_.emplace(key, list).first;
      bus.subscribe<T>(guard<T>([list](const T& sample) {
        for (std::size_t i = 0; i < list->size(); ++i) (*list)[i](&sample);
      }));
    }
    it->second->push_back([cb = std::move(callback)](const void* s) { cb(*static_cast<const T*>(s)); });
  }

  const std::map<std::string, std::size_t>& rejections() const { return rejections_; }
  std::size_t rejected_total() const;
  std::size_t accepted() const { return accepted_; }
  /// Senders seen to restart (a higher incarnation), counted per topic.
  std::size_t new_incarnations() const { return new_incarnations_; }
  /// Samples missed, as counted from gaps in each (topic, sender)'s sequence numbers: a sample accepted with
  /// counter c after c' (same incarnation) adds c - c' - 1. Over a reliable QoS this stays 0 unless the
  /// sender's own messages were rejected; over best effort it is the loss the receiver saw.
  std::size_t sequence_gaps() const { return sequence_gaps_; }
  /// The clock for the incarnation check (Unix seconds; default std::time). For tests.
  void set_clock(std::function<long long()> clock) { clock_ = std::move(clock); }
  /// Counts a rejection found by the caller (the same counters and log line).
  void record(std::string_view topic, const Rejection& r);

  const TeamDescription& team() const { return team_; }

  // Body checks, one per message type (public for the fuzzers and tests).
  std::optional<Rejection> check_body(const msg::Odometry& m) const;
  std::optional<Rejection> check_body(const msg::Measurement& m) const;
  std::optional<Rejection> check_body(const msg::MeasurementSet& m) const;
  std::optional<Rejection> check_body(const msg::Estimate& m) const;
  std::optional<Rejection> check_body(const msg::JointEstimate& m) const;
  std::optional<Rejection> check_body(const msg::LandmarkRequest& m) const;
  std::optional<Rejection> check_body(const msg::LandmarkMessage& m) const;
  std::optional<Rejection> check_body(const msg::UpdateMessage& m) const;
  std::optional<Rejection> check_body(const msg::UpdateMessageAlt& m) const;
  std::optional<Rejection> check_body(const msg::CiMessage& m) const;
  std::optional<Rejection> check_body(const msg::Heartbeat& m) const;
  std::optional<Rejection> check_body(const msg::TeamSnapshot& m) const;
  std::optional<Rejection> check_body(const msg::RepairRequest& m) const;
  std::optional<Rejection> check_body(const msg::DropReport& m) const;
  std::optional<Rejection> check_body(const msg::FeatureFrame& m) const;
  std::optional<Rejection> check_body(const msg::FeatureRequest& m) const;
  std::optional<Rejection> check_body(const msg::CloneWindow& m) const;
  std::optional<Rejection> check_body(const msg::CecVioState& m) const;
  std::optional<Rejection> check_body(const msg::CecVioCorrection& m) const;
  std::optional<Rejection> check_body(const msg::NeighbourReply& m) const;
  std::optional<Rejection> check_body(const msg::NavigationBroadcast& m) const;
  std::optional<Rejection> check_body(const msg::InformationSet& m) const;
  std::optional<Rejection> check_body(const msg::GraphUpdate& m) const;

private:
  std::optional<Rejection> check_erased(std::string_view topic, std::uint32_t sender,
                                        std::uint64_t seq, long long step, double stamp,
                                        const std::function<std::optional<Rejection>()>& body);

  TeamDescription team_;
  ValidationLimits limits_;
  std::optional<long long> current_step_;
  // (topic, sender) -> last sequence number. Looked up once per received sample: ordered by sender first
  // and searchable by string_view, so a lookup compares integers and neither allocates nor memcmp's
  // every topic name on the way down.
  struct SeqKeyLess {
    using is_transparent = void;
    template <class A, class B>
    bool operator()(const A& a, const B& b) const {
      return a.second != b.second ? a.second < b.second : std::string_view(a.first) < std::string_view(b.first);
    }
  };
  std::map<std::pair<std::string, std::uint32_t>, std::uint64_t, SeqKeyLess> last_seq_;
  std::map<std::string, std::size_t> rejections_;
  std::size_t accepted_ = 0;
  std::size_t new_incarnations_ = 0;
  std::size_t sequence_gaps_ = 0;
  std::function<long long()> clock_;
  std::map<std::pair<const void*, std::string>,
           std::shared_ptr<std::vector<std::function<void(const void*)>>>> fanout_;
};

/// Dimension of z for each measurement kind (3 for relative pose, ...); 0 for an invalid kind.
int measurement_dim(msg::MeasurementKind kind);

}  // namespace coopnav::transport

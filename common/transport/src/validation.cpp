#include "coopnav/transport/validation.hpp"

#include <ctime>

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

namespace coopnav::transport {

int TeamDescription::input_dim(std::uint32_t id) const {
  auto it = input_dims.find(id);
  return it == input_dims.end() ? 2 : it->second;
}

int measurement_dim(msg::MeasurementKind kind) {
  switch (kind) {
    case msg::RELATIVE_POSE: return 3;
    case msg::RELATIVE_POSITION: return 2;
    case msg::RANGE: return 1;
    case msg::BEARING: return 1;
    case msg::RANGE_BEARING: return 2;
    case msg::ABSOLUTE_POSITION: return 2;
    case msg::KNOWN_LANDMARK: return 2;
  }
  return 0;
}

namespace {

using R = std::optional<Rejection>;

Rejection fail(const char* category, const std::string& detail) { return {category, detail}; }

bool is_relative(msg::MeasurementKind k) {
  return k == msg::RELATIVE_POSE || k == msg::RELATIVE_POSITION || k == msg::RANGE ||
         k == msg::BEARING || k == msg::RANGE_BEARING;
}

// The name of a checked field, spelled out only when a check fails: an Alg. 3 message carries N entries
// and every receiver checks each, so building "Gamma[17]" eagerly cost more than the checks themselves.
class Name {
public:
  Name(const char* text) : text_(text) {}                     // NOLINT: implicit on purpose
  Name(const std::string& text) : text_(text.c_str()) {}      // NOLINT: used within the call only
  Name(const char* base, std::size_t index) : text_(base), index_(index), indexed_(true) {}
  std::string str() const {
    return indexed_ ? std::string(text_) + "[" + std::to_string(index_) + "]" : std::string(text_);
  }

private:
  const char* text_;
  std::size_t index_ = 0;
  bool indexed_ = false;
};

// Size and finiteness checks, shared by every message type. rows/cols < 0: any size.
class Checker {
public:
  explicit Checker(const ValidationLimits& l) : limits_(l) {}

  R vector(const std::vector<double>& v, long expected, const Name& name) const {
    if (v.size() > limits_.max_sequence_length) {
      return fail(reject::kOversized, name.str() + " has " + std::to_string(v.size()) + " values");
    }
    if (expected >= 0 && static_cast<long>(v.size()) != expected) {
      return fail(reject::kWrongSize, name.str() + " has " + std::to_string(v.size()) +
                                          " values, expected " + std::to_string(expected));
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        std::ostringstream os;
        os << name.str() << "[" << i << "] is " << v[i];
        return fail(reject::kNotFinite, os.str());
      }
    }
    return {};
  }

  R matrix(const msg::Matrix& m, long rows, long cols, const Name& name) const {
    if (m.data().size() > limits_.max_sequence_length) {
      return fail(reject::kOversized, name.str() + " has " + std::to_string(m.data().size()) + " values");
    }
    if (static_cast<unsigned long long>(m.rows()) * m.cols() != m.data().size()) {
      return fail(reject::kWrongSize, name.str() + " is declared " + std::to_string(m.rows()) + "x" +
                                          std::to_string(m.cols()) + " but carries " +
                                          std::to_string(m.data().size()) + " values");
    }
    if ((rows >= 0 && static_cast<long>(m.rows()) != rows) ||
        (cols >= 0 && static_cast<long>(m.cols()) != cols)) {
      return fail(reject::kWrongSize, name.str() + " is " + std::to_string(m.rows()) + "x" +
                                          std::to_string(m.cols()) + ", expected " +
                                          std::to_string(rows) + "x" + std::to_string(cols));
    }
    return vector(m.data(), -1, name);
  }

  template <class Seq>
  R length(const Seq& s, const Name& name) const {
    if (s.size() > limits_.max_sequence_length) {
      return fail(reject::kOversized, name.str() + " has " + std::to_string(s.size()) + " elements");
    }
    return {};
  }

private:
  const ValidationLimits& limits_;
};

#define COOPNAV_TRY(expr)         \
  do {                            \
    if (auto _r = (expr)) return _r; \
  } while (0)

}  // namespace

MessageValidator::MessageValidator(TeamDescription team, ValidationLimits limits)
    : team_(std::move(team)), limits_(limits) {}

std::size_t MessageValidator::rejected_total() const {
  std::size_t n = 0;
  for (const auto& [_, c] : rejections_) n += c;
  return n;
}

void MessageValidator::record(std::string_view topic, const Rejection& r) {
  ++rejections_[r.category];
  spdlog::warn("rejected {} ({}): {}", topic, r.category, r.detail);
}

std::optional<Rejection> MessageValidator::check_erased(
    std::string_view topic, std::uint32_t sender, std::uint64_t seq, long long step, double stamp,
    const std::function<std::optional<Rejection>()>& body) {
  const bool known_sender = team_.is_robot(sender) || sender == team_.fusion_center_id ||
                            sender >= team_.tool_id_base;
  if (!known_sender) {
    return fail(reject::kUnknownRobot, "sender " + std::to_string(sender) + " is not in the team");
  }
  if (!std::isfinite(stamp) || std::abs(stamp) > limits_.max_abs_stamp) {
    std::ostringstream os;
    os << "stamp " << stamp << " s";
    return fail(reject::kBadTime, os.str());
  }
  if (step < -1) return fail(reject::kBadValue, "step " + std::to_string(step) + " < -1");
  if (current_step_ && step >= 0) {
    if (step < *current_step_ - limits_.max_steps_behind) {
      return fail(reject::kStaleStep, "step " + std::to_string(step) + " while at step " +
                                          std::to_string(*current_step_));
    }
    if (step > *current_step_ + limits_.max_steps_ahead) {
      return fail(reject::kFutureStep, "step " + std::to_string(step) + " while at step " +
                                           std::to_string(*current_step_));
    }
  }
  // seq = (incarnation << 32) | counter (see validation.hpp): a restarted sender (higher incarnation) starts
  // its counter again and is accepted; anything of an older incarnation is a replay.
  const auto key = std::make_pair(topic, sender);
  auto it = last_seq_.find(key);
  const std::uint64_t inc = seq >> 32, ctr = seq & 0xffffffffull;
  const long long now = clock_ ? clock_() : static_cast<long long>(std::time(nullptr));
  if (inc > 0 && static_cast<long long>(inc) > now + limits_.max_incarnation_ahead_s) {
    return fail(reject::kFutureSequence, "seq " + std::to_string(seq) + " from " + std::to_string(sender) +
                                             ": incarnation " + std::to_string(inc) + " is ahead of the clock (" +
                                             std::to_string(now) + ")");
  }
  const std::uint64_t last = it == last_seq_.end() ? 0 : it->second;
  const std::uint64_t last_inc = last >> 32, last_ctr = last & 0xffffffffull;
  bool new_incarnation = false;
  if (it != last_seq_.end() && inc < last_inc) {
    return fail(reject::kReplayedSequence, "seq " + std::to_string(seq) + " from " + std::to_string(sender) +
                                               ": incarnation " + std::to_string(inc) + " is older than " +
                                               std::to_string(last_inc));
  }
  if (it == last_seq_.end() || inc > last_inc) {
    new_incarnation = it != last_seq_.end();
    if (ctr == 0 || ctr > limits_.max_sequence_jump) {
      return fail(ctr == 0 ? reject::kReplayedSequence : reject::kFutureSequence,
                  "seq " + std::to_string(seq) + " from " + std::to_string(sender) + ": counter " +
                      std::to_string(ctr) + (ctr == 0 ? " (counters start at 1)" : " jumps from 0"));
    }
  } else {
    if (ctr <= last_ctr) {
      return fail(reject::kReplayedSequence, "seq " + std::to_string(seq) + " from " +
                                                 std::to_string(sender) + " after " +
                                                 std::to_string(last));
    }
    if (ctr - last_ctr > limits_.max_sequence_jump) {
      return fail(reject::kFutureSequence, "seq " + std::to_string(seq) + " from " +
                                               std::to_string(sender) + " jumps from " +
                                               std::to_string(last));
    }
  }
  if (auto r = body()) return r;
  if (new_incarnation) {
    ++new_incarnations_;
    spdlog::info("{} from {}: new incarnation {} (was {}); its sequence numbers start again", topic, sender, inc,
                 last_inc);
  }
  if (it != last_seq_.end()) {
    if (!new_incarnation) sequence_gaps_ += static_cast<std::size_t>(ctr - last_ctr - 1);
    it->second = seq;
  } else {
    last_seq_.emplace(std::make_pair(std::string(topic), sender), seq);
  }
  return {};
}

// ---- per-type bodies -------------------------------------------------------------------------

namespace {
R robot(const TeamDescription& t, std::uint32_t id, const Name& what) {
  if (!t.is_robot(id)) return fail(reject::kUnknownRobot, what.str() + " " + std::to_string(id) + " is not in the team");
  return {};
}
}  // namespace

std::optional<Rejection> MessageValidator::check_body(const msg::Odometry& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "sender"));
  if (!std::isfinite(m.dt()) || m.dt() <= 0 || m.dt() > 3600) {
    std::ostringstream os;
    os << "dt " << m.dt() << " s is not in (0, 3600]";
    return fail(std::isfinite(m.dt()) ? reject::kBadValue : reject::kNotFinite, os.str());
  }
  const int nu = team_.input_dim(m.sender());
  COOPNAV_TRY(c.vector(m.u(), nu, "u"));
  COOPNAV_TRY(c.matrix(m.Q(), nu, nu, "Q"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::Measurement& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "observer"));
  const int dim = measurement_dim(m.kind());
  if (dim == 0) return fail(reject::kBadValue, "unknown measurement kind " + std::to_string(int(m.kind())));
  if (is_relative(m.kind())) {
    COOPNAV_TRY(robot(team_, m.target(), "target robot"));
    if (m.target() == m.sender()) return fail(reject::kBadValue, "robot measures itself");
  }
  COOPNAV_TRY(c.vector(m.z(), dim, "z"));
  COOPNAV_TRY(c.matrix(m.R(), dim, dim, "R"));
  if (m.kind() == msg::KNOWN_LANDMARK) {
    if (!team_.landmarks.empty() && !team_.landmarks.count(m.target())) {
      return fail(reject::kUnknownRobot, "landmark " + std::to_string(m.target()) + " is not known");
    }
    COOPNAV_TRY(c.vector(m.landmark_position(), 2, "landmark_position"));
    COOPNAV_TRY(c.matrix(m.landmark_covariance(), 2, 2, "landmark_covariance"));
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::MeasurementSet& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "sender"));
  COOPNAV_TRY(c.length(m.measurements(), "measurements"));
  for (std::size_t i = 0; i < m.measurements().size(); ++i) {
    const auto& z = m.measurements()[i];
    if (z.sender() != m.sender()) {
      return fail(reject::kBadValue, "measurements[" + std::to_string(i) + "] names observer " +
                                         std::to_string(z.sender()) + " in a set of " +
                                         std::to_string(m.sender()));
    }
    if (auto r = check_body(z)) {
      r->detail = "measurements[" + std::to_string(i) + "]: " + r->detail;
      return r;
    }
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::Estimate& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.robot(), "robot"));
  const int n = team_.state_dim(m.robot());
  COOPNAV_TRY(c.vector(m.x(), n, "x"));
  COOPNAV_TRY(c.matrix(m.P(), n, n, "P"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::JointEstimate& m) const {
  Checker c(limits_);
  COOPNAV_TRY(c.length(m.robots(), "robots"));
  if (m.robots().size() != m.state_sizes().size()) {
    return fail(reject::kWrongSize, "robots and state_sizes differ in length");
  }
  long total = 0;
  for (std::size_t i = 0; i < m.robots().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.robots()[i], "robot"));
    if (static_cast<int>(m.state_sizes()[i]) != team_.state_dim(m.robots()[i])) {
      return fail(reject::kWrongSize, "state size of robot " + std::to_string(m.robots()[i]));
    }
    total += m.state_sizes()[i];
  }
  COOPNAV_TRY(c.vector(m.x(), total, "x"));
  COOPNAV_TRY(c.matrix(m.P(), total, total, "P"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::LandmarkRequest& m) const {
  COOPNAV_TRY(robot(team_, m.sender(), "master"));
  COOPNAV_TRY(robot(team_, m.landmark_robot(), "landmark robot"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::LandmarkMessage& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "landmark robot"));
  COOPNAV_TRY(robot(team_, m.master(), "master"));
  const int n = team_.state_dim(m.sender());
  COOPNAV_TRY(c.vector(m.x(), n, "x"));
  // Phi is n x n (IMDCL) or empty (covariance intersection keeps none).
  const long phi_n = m.Phi().rows() == 0 && m.Phi().cols() == 0 ? 0 : n;
  COOPNAV_TRY(c.matrix(m.Phi(), phi_n, phi_n, "Phi"));
  COOPNAV_TRY(c.matrix(m.P(), n, n, "P"));
  COOPNAV_TRY(c.length(m.Pi(), "Pi"));
  if (m.pi_ids().size() != m.Pi().size()) return fail(reject::kWrongSize, "pi_ids and Pi differ in length");
  for (std::size_t i = 0; i < m.Pi().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.pi_ids()[i], Name("pi_ids", i)));
    COOPNAV_TRY(c.matrix(m.Pi()[i], n, team_.state_dim(m.pi_ids()[i]), Name("Pi", i)));
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::UpdateMessage& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "master"));
  COOPNAV_TRY(robot(team_, m.landmark_robot(), "landmark robot"));
  const long dim = static_cast<long>(m.r_bar().size());
  if (dim > 3) return fail(reject::kWrongSize, "r_bar has " + std::to_string(dim) + " values, expected 1..3");
  if (dim == 0) {  // a gated-out update: nothing may be attached
    for (const auto* M : {&m.Gamma_a(), &m.Gamma_b(), &m.PhiT_HT_Sinv_a(), &m.PhiT_HT_Sinv_b()}) {
      COOPNAV_TRY(c.matrix(*M, 0, 0, "matrix of a gated-out update"));
    }
    return {};
  }
  COOPNAV_TRY(c.vector(m.r_bar(), dim, "r_bar"));
  const int na = team_.state_dim(m.sender());
  const int nb = team_.state_dim(m.landmark_robot());
  COOPNAV_TRY(c.matrix(m.Gamma_a(), na, dim, "Gamma_a"));
  COOPNAV_TRY(c.matrix(m.Gamma_b(), nb, dim, "Gamma_b"));
  COOPNAV_TRY(c.matrix(m.PhiT_HT_Sinv_a(), na, dim, "PhiT_HT_Sinv_a"));
  COOPNAV_TRY(c.matrix(m.PhiT_HT_Sinv_b(), nb, dim, "PhiT_HT_Sinv_b"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::UpdateMessageAlt& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "master"));
  COOPNAV_TRY(robot(team_, m.landmark_robot(), "landmark robot"));
  const long dim = static_cast<long>(m.r_bar().size());
  if (dim > 3) return fail(reject::kWrongSize, "r_bar has " + std::to_string(dim) + " values, expected 1..3");
  if (dim == 0 && !m.Gamma().empty()) return fail(reject::kWrongSize, "a gated-out update carries Gamma");
  COOPNAV_TRY(c.vector(m.r_bar(), dim, "r_bar"));
  COOPNAV_TRY(c.length(m.Gamma(), "Gamma"));
  if (m.gamma_ids().size() != m.Gamma().size()) return fail(reject::kWrongSize, "gamma_ids and Gamma differ in length");
  for (std::size_t i = 0; i < m.Gamma().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.gamma_ids()[i], Name("gamma_ids", i)));
    COOPNAV_TRY(c.matrix(m.Gamma()[i], team_.state_dim(m.gamma_ids()[i]), dim, Name("Gamma", i)));
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::CiMessage& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "sender"));
  COOPNAV_TRY(robot(team_, m.target(), "target"));
  if (!(m.omega() >= 0.0 && m.omega() <= 1.0)) {
    std::ostringstream os;
    os << "omega " << m.omega() << " not in [0, 1]";
    return fail(std::isfinite(m.omega()) ? reject::kBadValue : reject::kNotFinite, os.str());
  }
  if (m.kind() != msg::POSE_ESTIMATE && m.kind() != msg::DIRECT_UPDATE) {
    return fail(reject::kBadValue, "unknown CI kind");
  }
  // An empty estimate marks an update slot that produced nothing for the target (absolute, gated).
  const long n = m.x().empty() && m.P().data().empty() ? 0 : team_.state_dim(m.target());
  COOPNAV_TRY(c.vector(m.x(), n, "x"));
  COOPNAV_TRY(c.matrix(m.P(), n, n, "P"));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::Heartbeat& m) const {
  if (m.role() != msg::AGENT && m.role() != msg::FUSION_CENTER && m.role() != msg::TOOL) {
    return fail(reject::kBadValue, "unknown role " + std::to_string(int(m.role())));
  }
  if (m.role() == msg::AGENT) COOPNAV_TRY(robot(team_, m.sender(), "agent"));
  if (m.admit() != 0) {
    if (m.role() != msg::AGENT) return fail(reject::kBadValue, "admit set by a non-agent");
    COOPNAV_TRY(robot(team_, m.admit(), "admit"));  // admit = sender: a request to be admitted
  }
  if (!m.removed().empty()) {
    if (m.role() != msg::AGENT) return fail(reject::kBadValue, "removed set by a non-agent");
    if (m.removed().size() >= team_.state_dims.size()) {
      return fail(reject::kWrongSize, "removed lists " + std::to_string(m.removed().size()) + " robots of a team of " +
                                          std::to_string(team_.state_dims.size()));
    }
    for (std::size_t i = 0; i < m.removed().size(); ++i) {
      COOPNAV_TRY(robot(team_, m.removed()[i], "removed[" + std::to_string(i) + "]"));
      if (m.removed()[i] == m.sender()) return fail(reject::kBadValue, "removed lists the sender itself");
    }
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::RepairRequest& m) const {
  COOPNAV_TRY(robot(team_, m.sender(), "sender"));
  COOPNAV_TRY(robot(team_, m.robot(), "robot"));
  if (m.step() < 0) return fail(reject::kBadValue, "repair of step " + std::to_string(m.step()));
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::DropReport& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "sender"));
  if (m.step() < 0) return fail(reject::kBadValue, "drop at step " + std::to_string(m.step()));
  if (m.robots().empty() || m.robots().size() >= team_.state_dims.size()) {
    return fail(reject::kWrongSize, "drops " + std::to_string(m.robots().size()) + " robots of a team of " +
                                        std::to_string(team_.state_dims.size()));
  }
  for (std::size_t i = 0; i < m.robots().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.robots()[i], "robots[" + std::to_string(i) + "]"));
    if (i > 0 && m.robots()[i] <= m.robots()[i - 1]) return fail(reject::kBadValue, "robots not ascending");
    if (m.robots()[i] == m.sender()) return fail(reject::kBadValue, "drops the sender itself");
  }
  const auto dropped = [&](uint32_t r) { return std::binary_search(m.robots().begin(), m.robots().end(), r); };
  // Members are at most one step apart, so nothing of theirs is held for a step after step + 2.
  const auto in_window = [&](long long s) { return s >= m.step() && s <= m.step() + 2; };
  COOPNAV_TRY(c.length(m.hb_robot(), "hb_robot"));
  COOPNAV_TRY(c.length(m.slot_robot(), "slot_robot"));
  if (m.hb_step().size() != m.hb_robot().size() || m.hb_updates().size() != m.hb_robot().size()) {
    return fail(reject::kWrongSize, "hb_robot, hb_step and hb_updates differ in length");
  }
  if (m.slot_step().size() != m.slot_robot().size() || m.slot_order().size() != m.slot_robot().size()) {
    return fail(reject::kWrongSize, "slot_robot, slot_step and slot_order differ in length");
  }
  for (std::size_t i = 0; i < m.hb_robot().size(); ++i) {
    if (!dropped(m.hb_robot()[i])) return fail(reject::kBadValue, "hb_robot[" + std::to_string(i) + "] is not dropped");
    if (!in_window(m.hb_step()[i])) return fail(reject::kBadValue, "hb_step[" + std::to_string(i) + "] out of the drop's steps");
    if (m.hb_updates()[i] > limits_.max_sequence_length) return fail(reject::kWrongSize, "hb_updates[" + std::to_string(i) + "] too large");
  }
  for (std::size_t i = 0; i < m.slot_robot().size(); ++i) {
    if (!dropped(m.slot_robot()[i])) return fail(reject::kBadValue, "slot_robot[" + std::to_string(i) + "] is not dropped");
    if (!in_window(m.slot_step()[i])) return fail(reject::kBadValue, "slot_step[" + std::to_string(i) + "] out of the drop's steps");
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::TeamSnapshot& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.sender(), "leader"));
  COOPNAV_TRY(robot(team_, m.admitted(), "admitted"));
  COOPNAV_TRY(c.length(m.members(), "members"));
  COOPNAV_TRY(c.length(m.Pi(), "Pi"));
  bool has_admitted = false;
  for (std::size_t i = 0; i < m.members().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.members()[i], "members[" + std::to_string(i) + "]"));
    if (i > 0 && m.members()[i] <= m.members()[i - 1]) return fail(reject::kBadValue, "members not ascending");
    has_admitted = has_admitted || m.members()[i] == m.admitted();
  }
  if (!has_admitted) return fail(reject::kBadValue, "members lack the admitted robot");
  if (m.pair_first().size() != m.Pi().size() || m.pair_second().size() != m.Pi().size()) {
    return fail(reject::kWrongSize, "pair_first, pair_second and Pi differ in length");
  }
  for (std::size_t i = 0; i < m.Pi().size(); ++i) {
    const auto j = m.pair_first()[i], l = m.pair_second()[i];
    COOPNAV_TRY(robot(team_, j, "pair_first[" + std::to_string(i) + "]"));
    COOPNAV_TRY(robot(team_, l, "pair_second[" + std::to_string(i) + "]"));
    if (j >= l) return fail(reject::kBadValue, "pair " + std::to_string(i) + " not ascending");
    COOPNAV_TRY(c.matrix(m.Pi()[i], team_.state_dim(j), team_.state_dim(l), "Pi[" + std::to_string(i) + "]"));
  }
  return {};
}

// VIO and graph messages: well-formed, finite and bounded; their estimators check the dimensions
// against their own state layout.
std::optional<Rejection> MessageValidator::check_body(const msg::FeatureFrame& m) const {
  Checker c(limits_);
  COOPNAV_TRY(c.length(m.features(), "features"));
  for (const auto& f : m.features()) {
    if (!std::isfinite(f.u()) || !std::isfinite(f.v())) return fail(reject::kNotFinite, "feature coordinates");
    COOPNAV_TRY(c.length(f.descriptor(), "descriptor"));
  }
  if (!std::isfinite(m.oldest_clone())) return fail(reject::kNotFinite, "oldest_clone");
  if (m.imaged() && m.oldest_clone() > m.stamp()) return fail(reject::kBadValue, "oldest_clone after the image");
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::FeatureRequest& m) const {
  Checker c(limits_);
  COOPNAV_TRY(c.length(m.asks(), "asks"));
  for (std::size_t i = 0; i < m.asks().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.asks()[i].target(), Name("asks", i).str() + ".target"));
    if (m.asks()[i].target() == m.sender()) return fail(reject::kBadValue, Name("asks", i).str() + ".target is the sender");
    COOPNAV_TRY(c.vector(m.asks()[i].stamps(), -1, Name("asks", i).str() + ".stamps"));
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::CloneWindow& m) const {
  Checker c(limits_);
  COOPNAV_TRY(c.vector(m.imu_state(), 16, "imu_state"));
  COOPNAV_TRY(c.vector(m.imu_state_fej(), 16, "imu_state_fej"));
  COOPNAV_TRY(c.vector(m.clone_stamps(), -1, "clone_stamps"));
  COOPNAV_TRY(c.vector(m.clone_poses(), static_cast<long>(7 * m.clone_stamps().size()), "clone_poses"));
  COOPNAV_TRY(c.vector(m.clone_poses_fej(), static_cast<long>(7 * m.clone_stamps().size()), "clone_poses_fej"));
  COOPNAV_TRY(c.vector(m.calibration(), -1, "calibration"));
  if (m.calibration().size() % 16 != 0) return fail(reject::kWrongSize, "calibration is not 16 per camera");
  if (!std::isfinite(m.stamp())) return fail(reject::kNotFinite, "window stamp");
  COOPNAV_TRY(c.matrix(m.P(), -1, -1, "P"));
  if (m.P().rows() != m.P().cols()) return fail(reject::kWrongSize, "P is not square");
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::CecVioState& m) const {
  Checker c(limits_);
  COOPNAV_TRY(check_body(m.window()));
  if (m.factor_ids().size() != m.sigma().size()) return fail(reject::kWrongSize, "factor_ids and sigma differ in length");
  for (std::size_t i = 0; i < m.sigma().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.factor_ids()[i], Name("factor_ids", i)));
    COOPNAV_TRY(c.matrix(m.sigma()[i], m.window().P().rows(), -1, Name("sigma", i)));
  }
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::CecVioCorrection& m) const {
  Checker c(limits_);
  if (!std::isfinite(m.update_ms()) || m.update_ms() < 0) return fail(reject::kBadValue, "update_ms");
  COOPNAV_TRY(robot(team_, m.target(), "target"));
  COOPNAV_TRY(check_body(m.window()));
  if (m.factor_ids().size() != m.sigma().size()) return fail(reject::kWrongSize, "factor_ids and sigma differ in length");
  for (std::size_t i = 0; i < m.sigma().size(); ++i) {
    COOPNAV_TRY(robot(team_, m.factor_ids()[i], Name("factor_ids", i)));
    COOPNAV_TRY(c.matrix(m.sigma()[i], m.window().P().rows(), -1, Name("sigma", i)));
  }
  return {};
}

// The reply's sizes and values; its meaning (clones increasing, observations at its clones, P's size for its
// cameras and clones, symmetry) is checked by vio::validate_reply after the wire form is decoded.
std::optional<Rejection> MessageValidator::check_body(const msg::NeighbourReply& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.requester(), "requester"));
  COOPNAV_TRY(c.length(m.cameras(), "cameras"));
  for (std::size_t i = 0; i < m.cameras().size(); ++i) {
    COOPNAV_TRY(c.vector(m.cameras()[i].calibration(), 16, Name("cameras", i).str() + ".calibration"));
    if (m.cameras()[i].model() > 1) return fail(reject::kBadValue, Name("cameras", i).str() + ".model");
  }
  const long clones = static_cast<long>(m.clone_stamps().size());
  COOPNAV_TRY(c.vector(m.clone_stamps(), -1, "clone_stamps"));
  COOPNAV_TRY(c.vector(m.clone_poses(), 7 * clones, "clone_poses"));
  COOPNAV_TRY(c.vector(m.clone_poses_fej(), 7 * clones, "clone_poses_fej"));
  COOPNAV_TRY(c.length(m.tracks(), "tracks"));
  for (std::size_t i = 0; i < m.tracks().size(); ++i) {
    const auto& t = m.tracks()[i];
    const long n = static_cast<long>(t.stamps().size());
    COOPNAV_TRY(c.vector(t.stamps(), -1, Name("tracks", i).str() + ".stamps"));
    COOPNAV_TRY(c.length(t.cameras(), Name("tracks", i).str() + ".cameras"));
    if (static_cast<long>(t.cameras().size()) != n) return fail(reject::kWrongSize, Name("tracks", i).str() + ".cameras");
    COOPNAV_TRY(c.vector(t.uv(), 2 * n, Name("tracks", i).str() + ".uv"));
  }
  COOPNAV_TRY(c.matrix(m.P(), -1, -1, "P"));
  if (m.P().rows() != m.P().cols()) return fail(reject::kWrongSize, "P is not square");
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::NavigationBroadcast& m) const {
  Checker c(limits_);
  const long n = static_cast<long>(m.zeta().size());
  COOPNAV_TRY(c.vector(m.zeta(), -1, "zeta"));
  COOPNAV_TRY(c.matrix(m.P(), -1, -1, "P"));
  if (m.P().rows() != m.P().cols()) return fail(reject::kWrongSize, "P is not square");
  (void)n;
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::InformationSet& m) const {
  Checker c(limits_);
  COOPNAV_TRY(robot(team_, m.requester(), "requester"));
  COOPNAV_TRY(c.vector(m.zeta(), -1, "zeta"));
  COOPNAV_TRY(c.vector(m.y(), -1, "y"));
  const long n = m.P().rows();
  COOPNAV_TRY(c.matrix(m.P(), n, n, "P"));
  COOPNAV_TRY(c.matrix(m.R(), -1, -1, "R"));
  for (const auto* M : {&m.Phi_alpha_beta(), &m.Q_alpha_beta()}) COOPNAV_TRY(c.matrix(*M, n, n, "transition/noise matrix"));
  // beta -> gamma: absent (0 x 0) when the thread does not go on past t_i.
  for (const auto* M : {&m.Phi_beta_gamma(), &m.Q_beta_gamma()}) {
    if (M->rows() != 0 || M->cols() != 0) COOPNAV_TRY(c.matrix(*M, n, n, "transition/noise matrix"));
  }
  if (!std::isfinite(m.t_alpha()) || !std::isfinite(m.t_gamma())) return fail(reject::kNotFinite, "t_alpha/t_gamma");
  return {};
}

std::optional<Rejection> MessageValidator::check_body(const msg::GraphUpdate& m) const {
  Checker c(limits_);
  COOPNAV_TRY(c.length(m.participants(), "participants"));
  for (const auto& p : m.participants()) {
    COOPNAV_TRY(robot(team_, p.robot(), "participant"));
    for (const auto* M : {&p.H(), &p.D(), &p.R(), &p.P(), &p.Phi_alpha_beta(), &p.Q_alpha_beta(),
                          &p.Phi_beta_gamma(), &p.Q_beta_gamma()}) {
      COOPNAV_TRY(c.matrix(*M, -1, -1, "participant matrix"));
    }
  }
  COOPNAV_TRY(c.matrix(m.K_q(), -1, -1, "K_q"));
  COOPNAV_TRY(c.vector(m.residual(), -1, "residual"));
  COOPNAV_TRY(c.length(m.cross_covariances(), "cross_covariances"));
  for (const auto& x : m.cross_covariances()) {
    if (x.i() >= m.participants().size() || x.j() >= m.participants().size()) {
      return fail(reject::kBadValue, "cross covariance names a participant that is not listed");
    }
    COOPNAV_TRY(c.matrix(x.P_ij(), -1, -1, "P_ij"));
  }
  return {};
}

}  // namespace coopnav::transport

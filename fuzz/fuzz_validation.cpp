// libFuzzer target: the message validation layer (common/transport/include/coopnav/transport/validation.hpp)
// fed with IDL messages that Fast CDR deserializes from the fuzz bytes, the way a DDS reader would hand them
// over.
//
// Input: a sequence of records [type byte][CDR bytes of one message of that type]...; every record goes
// through one MessageValidator (so replayed / future sequence numbers across records are exercised).
// Byte 0 chooses the validator's current step (unset, 0, or 5000).
//
// What counts as a bug (the fuzzer aborts): check() throwing (it is documented never to throw), any
// sanitizer report, or an accepted message the consumers cannot use: a matrix that is not well formed,
// a non-finite number, a dimension that does not match the team, a from_msg / to_eigen that throws.
// A CDR stream that Fast CDR refuses (NotEnoughMemory, BadParam) is no bug: the DDS reader drops it.
//
// Seeds: with COOPNAV_FUZZ_WRITE_SEEDS=DIR the target writes one valid message of every type into DIR
// (deploy/fuzz.sh does this), built like the validation tests build theirs.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "coopnav/protocol/convert.hpp"
#include "coopnav/transport/validation.hpp"

using namespace coopnav;
using protocol::to_msg;

namespace {

[[noreturn]] void bug(const std::string& what) {
  std::fprintf(stderr, "fuzz_validation: accepted a message the consumers cannot use: %s\n", what.c_str());
  std::abort();
}

transport::TeamDescription team() {
  transport::TeamDescription t;
  for (std::uint32_t i = 1; i <= 4; ++i) t.state_dims[i] = 3;
  t.state_dims[5] = 6;  // a robot of another state size
  t.input_dims[5] = 3;
  t.landmarks[11] = true;
  t.landmarks[12] = true;
  return t;
}

void finite(const std::vector<double>& v, const char* what) {
  for (double d : v) {
    if (!std::isfinite(d)) bug(std::string(what) + " holds a non-finite value");
  }
}
Eigen::MatrixXd matrix(const msg::Matrix& m, long rows, long cols, const char* what) {
  if (!protocol::well_formed(m)) bug(std::string(what) + " is not well formed");
  finite(m.data(), what);
  Eigen::MatrixXd e = protocol::to_eigen(m);
  if ((rows >= 0 && e.rows() != rows) || (cols >= 0 && e.cols() != cols)) {
    bug(std::string(what) + " is " + std::to_string(e.rows()) + "x" + std::to_string(e.cols()) + ", expected " +
        std::to_string(rows) + "x" + std::to_string(cols));
  }
  return e;
}

/// A state x of dimension n with its n x n covariance P ("<what> x of the wrong size", "<P_what> ...").
void state(const std::vector<double>& x, const msg::Matrix& P, long n, const char* what, const char* P_what) {
  if (static_cast<long>(x.size()) != n) bug(std::string(what) + " x of the wrong size");
  finite(x, "x");
  matrix(P, n, n, P_what);
}
/// The residual r_bar of an update message (at most 3 rows); returns its length.
long r_bar(const std::vector<double>& r) {
  const long d = static_cast<long>(r.size());
  if (d > 3) bug("r_bar longer than 3");
  finite(r, "r_bar");
  return d;
}

// What the consumers of each accepted message rely on (the estimators convert with these calls).
void use(const transport::TeamDescription& t, const msg::Odometry& m) {
  const auto o = protocol::from_msg(m);
  if (static_cast<long>(m.u().size()) != t.input_dim(m.sender())) bug("odometry u of the wrong size");
  finite(m.u(), "u");
  matrix(m.Q(), t.input_dim(m.sender()), t.input_dim(m.sender()), "Q");
  if (!(m.dt() > 0)) bug("odometry dt <= 0");
  (void)o;
}
void use(const transport::TeamDescription& t, const msg::Measurement& m) {
  const auto s = protocol::from_msg(m);
  const int dim = transport::measurement_dim(m.kind());
  if (dim <= 0) bug("unknown measurement kind");
  if (static_cast<int>(m.z().size()) != dim) bug("z of the wrong size");
  finite(m.z(), "z");
  matrix(m.R(), dim, dim, "R");
  if (!t.is_robot(m.sender())) bug("measurement of an unknown observer");
  (void)s;
}
void use(const transport::TeamDescription& t, const msg::MeasurementSet& m) {
  for (const auto& z : m.measurements()) use(t, z);
}
void use(const transport::TeamDescription& t, const msg::Estimate& m) {
  state(m.x(), m.P(), t.state_dim(m.robot()), "estimate", "P");
}
void use(const transport::TeamDescription& t, const msg::JointEstimate& m) {
  long n = 0;
  for (auto id : m.robots()) n += t.state_dim(id);
  state(m.x(), m.P(), n, "joint", "joint P");
}
void use(const transport::TeamDescription& t, const msg::LandmarkMessage& m) {
  const int n = t.state_dim(m.sender());
  state(m.x(), m.P(), n, "landmark", "P");
  if (m.Phi().rows() != 0 || m.Phi().cols() != 0) matrix(m.Phi(), n, n, "Phi");
  if (m.pi_ids().size() != m.Pi().size()) bug("pi_ids and Pi differ");
  for (std::size_t i = 0; i < m.Pi().size(); ++i) matrix(m.Pi()[i], n, t.state_dim(m.pi_ids()[i]), "Pi");
}
void use(const transport::TeamDescription& t, const msg::UpdateMessage& m) {
  const long d = r_bar(m.r_bar());
  const long na = d == 0 ? 0 : t.state_dim(m.sender()), nb = d == 0 ? 0 : t.state_dim(m.landmark_robot());
  matrix(m.Gamma_a(), na, d, "Gamma_a");
  matrix(m.Gamma_b(), nb, d, "Gamma_b");
  matrix(m.PhiT_HT_Sinv_a(), na, d, "PhiT_HT_Sinv_a");
  matrix(m.PhiT_HT_Sinv_b(), nb, d, "PhiT_HT_Sinv_b");
}
void use(const transport::TeamDescription& t, const msg::UpdateMessageAlt& m) {
  const long d = r_bar(m.r_bar());
  if (m.gamma_ids().size() != m.Gamma().size()) bug("gamma_ids and Gamma differ");
  for (std::size_t i = 0; i < m.Gamma().size(); ++i) matrix(m.Gamma()[i], t.state_dim(m.gamma_ids()[i]), d, "Gamma");
}
void use(const transport::TeamDescription& t, const msg::CiMessage& m) {
  if (!(m.omega() >= 0 && m.omega() <= 1)) bug("omega outside [0, 1]");
  state(m.x(), m.P(), m.x().empty() ? 0 : t.state_dim(m.target()), "CI", "CI P");
}
void use(const transport::TeamDescription&, const msg::CloneWindow& m) {
  finite(m.imu_state(), "imu_state");
  matrix(m.P(), m.P().rows(), m.P().rows(), "clone P");
}
void use(const transport::TeamDescription&, const msg::NavigationBroadcast& m) {
  finite(m.zeta(), "zeta");
  matrix(m.P(), m.P().rows(), m.P().rows(), "broadcast P");
}
void use(const transport::TeamDescription& t, const msg::Heartbeat& m) {
  for (auto r : m.removed()) {
    if (!t.is_robot(r) || r == m.sender()) bug("Heartbeat removes an unknown robot or its sender");
  }
}
void use(const transport::TeamDescription& t, const msg::RepairRequest& m) {
  if (!t.is_robot(m.robot()) || m.step() < 0) bug("RepairRequest for an unknown robot or a negative step");
}
template <class T>
void use(const transport::TeamDescription&, const T&) {}

using Check = void (*)(transport::MessageValidator&, eprosima::fastcdr::Cdr&);

template <class T>
void check_one(transport::MessageValidator& v, eprosima::fastcdr::Cdr& cdr) {
  T sample;
  sample.deserialize(cdr);  // throws fastcdr exceptions on a short / bad stream: caught by the caller
  std::optional<transport::Rejection> r;
  try {
    r = v.check(sample);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_validation: MessageValidator::check threw: %s\n", e.what());
    std::abort();
  }
  if (!r) {
    use(v.team(), sample);
  } else if (r->category.empty() || r->detail.empty()) {
    bug("a rejection without a category or detail");
  }
}

const Check kChecks[] = {
    check_one<msg::Odometry>,         check_one<msg::Measurement>,      check_one<msg::MeasurementSet>,
    check_one<msg::Estimate>,         check_one<msg::JointEstimate>,    check_one<msg::LandmarkRequest>,
    check_one<msg::LandmarkMessage>,  check_one<msg::UpdateMessage>,    check_one<msg::UpdateMessageAlt>,
    check_one<msg::CiMessage>,        check_one<msg::Heartbeat>,        check_one<msg::FeatureFrame>,
    check_one<msg::FeatureRequest>,   check_one<msg::CloneWindow>,      check_one<msg::CecVioState>,
    check_one<msg::CecVioCorrection>, check_one<msg::NeighbourReply>, check_one<msg::NavigationBroadcast>,
    check_one<msg::InformationSet>,   check_one<msg::GraphUpdate>,      check_one<msg::TeamSnapshot>,
    check_one<msg::RepairRequest>,
};
constexpr std::size_t kTypes = sizeof(kChecks) / sizeof(kChecks[0]);

// ---- seeds: one valid message of each localization type --------------------------------------------

template <class T>
void header(T& m, std::uint32_t sender, std::uint64_t seq) {
  m.sender(sender);
  m.seq(seq);
  m.step(10);
  m.stamp(1.0);
}

template <class T>
void write_seed(const std::filesystem::path& dir, std::uint8_t type, const T& m) {
  std::vector<char> buf(1 << 16);
  eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
  eprosima::fastcdr::Cdr cdr(fb);
  cdr << type;  // the record's type byte, then the message: the layout LLVMFuzzerTestOneInput reads
  m.serialize(cdr);
  std::ofstream f(dir / ("seed_" + std::to_string(type)), std::ios::binary);
  const char mode = 1;  // validator at step 0
  f.write(&mode, 1);
  f.write(buf.data(), static_cast<std::streamsize>(cdr.getSerializedDataLength()));
}

void write_seeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto I = [](int r, int c) { return to_msg(Eigen::MatrixXd::Identity(r, c)); };
  msg::Odometry o;
  header(o, 1, 1);
  o.dt(0.1);
  o.u({0.5, 0.1});
  o.Q(I(2, 2));
  write_seed(dir, 0, o);
  msg::Measurement z;
  header(z, 3, 1);
  z.kind(msg::RELATIVE_POSE);
  z.target(1);
  z.z({1.0, 2.0, 0.1});
  z.R(I(3, 3));
  write_seed(dir, 1, z);
  msg::MeasurementSet s;
  header(s, 3, 1);
  s.measurements({z});
  write_seed(dir, 2, s);
  msg::Estimate e;
  header(e, 1, 1);
  e.robot(2);
  e.x({1, 2, 3});
  e.P(I(3, 3));
  write_seed(dir, 3, e);
  msg::JointEstimate j;
  header(j, 0, 1);
  j.robots({1, 2});
  j.state_sizes({3, 3});
  j.x({1, 2, 3, 4, 5, 6});
  j.P(I(6, 6));
  write_seed(dir, 4, j);
  msg::LandmarkRequest q;
  header(q, 1, 1);
  q.landmark_robot(2);
  write_seed(dir, 5, q);
  msg::LandmarkMessage l;
  header(l, 2, 1);
  l.master(1);
  l.x({1, 2, 3});
  l.Phi(I(3, 3));
  l.P(I(3, 3));
  l.pi_ids({3, 5});
  l.Pi({I(3, 3), I(3, 6)});
  write_seed(dir, 6, l);
  msg::UpdateMessage u;
  header(u, 1, 1);
  u.landmark_robot(2);
  u.r_bar({0.1, 0.2, 0.3});
  u.Gamma_a(I(3, 3));
  u.Gamma_b(I(3, 3));
  u.PhiT_HT_Sinv_a(I(3, 3));
  u.PhiT_HT_Sinv_b(I(3, 3));
  write_seed(dir, 7, u);
  msg::UpdateMessageAlt a;
  header(a, 1, 1);
  a.landmark_robot(2);
  a.r_bar({0.1, 0.2});
  a.gamma_ids({1, 2, 5});
  a.Gamma({I(3, 2), I(3, 2), I(6, 2)});
  write_seed(dir, 8, a);
  msg::CiMessage c;
  header(c, 1, 1);
  c.target(2);
  c.kind(msg::POSE_ESTIMATE);
  c.omega(0.5);
  c.x({1, 2, 3});
  c.P(I(3, 3));
  write_seed(dir, 9, c);
  msg::Heartbeat h;
  header(h, 1, 1);
  h.role(msg::AGENT);
  h.updates(2);
  write_seed(dir, 10, h);
  // VIO and graph types: default-constructed samples from a known sender.
  write_seed(dir, 11, msg::FeatureFrame{});
  write_seed(dir, 12, msg::FeatureRequest{});
  write_seed(dir, 13, msg::CloneWindow{});
  write_seed(dir, 14, msg::CecVioState{});
  write_seed(dir, 15, msg::CecVioCorrection{});
  write_seed(dir, 16, msg::NeighbourReply{});
  write_seed(dir, 17, msg::NavigationBroadcast{});
  write_seed(dir, 18, msg::InformationSet{});
  write_seed(dir, 19, msg::GraphUpdate{});
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  if (const char* dir = std::getenv("COOPNAV_FUZZ_WRITE_SEEDS")) write_seeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  transport::MessageValidator v(team());
  if (data[0] % 3 == 1) v.set_current_step(0);
  if (data[0] % 3 == 2) v.set_current_step(5000);
  // Fast CDR reads from a mutable buffer: copy the input.
  std::vector<char> bytes(data + 1, data + size);
  eprosima::fastcdr::FastBuffer fb(bytes.data(), bytes.size());
  eprosima::fastcdr::Cdr cdr(fb);
  for (int record = 0; record < 16 && cdr.getSerializedDataLength() < bytes.size(); ++record) {
    std::uint8_t type = 0;
    try {
      cdr >> type;
      kChecks[type % kTypes](v, cdr);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      break;  // Fast CDR refused the stream; a DDS reader would drop the sample
    }
  }
  return 0;
}

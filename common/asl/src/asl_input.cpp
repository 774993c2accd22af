// An ASL directory through the front end into a data::RunInput (asl_run.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "coopnav/asl/asl_run.hpp"
#include "coopnav/protocol/msckf_node.hpp"
#include "coopnav/vio/quat.hpp"
#include "coopnav/vio_sim/recorded_stream.hpp"

namespace coopnav::asl {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

/// cam1's track ids start here (cam0's at options.tracker.first_id); the MSCKF's feature ids are 64-bit.
constexpr std::uint64_t kSecondCameraIds = 1'000'000'000;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), std::floor(q * static_cast<double>(v.size()))));
  return v[i];
}

cv::Mat read_gray(const datasets::EurocImage& im) {
  cv::Mat m = cv::imread(im.path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw datasets::DatasetError(im.path, 0, "cannot read the image (data.csv line " + std::to_string(im.line) + ")");
  return m;
}

/// Ground truth pose at t_ns, or a DatasetError naming the source.
Eigen::Isometry3d truth_at(const datasets::EurocSequence& seq, std::int64_t t_ns) {
  const auto T = datasets::interpolate_pose(seq.ground_truth, t_ns);
  if (!T) {
    throw datasets::DatasetError(seq.ground_truth_source, 0,
                                 "no ground truth at t = " + std::to_string(t_ns) + " ns (outside its samples, or a gap "
                                 "of more than 0.1 s): the filter starts from the ground truth at the first image");
  }
  return *T;
}

/// Velocity and biases of the ground truth at t_ns: linear between the samples around it (17 columns); without
/// them (TUM VI mocap) the velocity by central differences over +-50 ms and zero biases.
void truth_rates(const datasets::EurocSequence& seq, std::int64_t t_ns, const Eigen::Matrix3d& R_B_I,
                 vio::ImuState& imu) {
  const auto& gt = seq.ground_truth;
  auto it = std::lower_bound(gt.begin(), gt.end(), t_ns, [](const datasets::EurocGroundTruth& g, std::int64_t t) { return g.t_ns < t; });
  if (it == gt.end()) --it;
  const auto hi = it, lo = it == gt.begin() ? it : std::prev(it);
  const double w = hi->t_ns == lo->t_ns ? 0.0 : static_cast<double>(t_ns - lo->t_ns) / static_cast<double>(hi->t_ns - lo->t_ns);
  if (it->has_velocity_biases) {
    imu.v_G_I = (1 - w) * lo->v_W_B + w * hi->v_W_B;
    // EuRoC's biases are of the body frame B = the IMU's sensor frame (imu0 T_BS = I); rotate into I in general.
    imu.b_g = R_B_I.transpose() * ((1 - w) * lo->b_w + w * hi->b_w);
    imu.b_a = R_B_I.transpose() * ((1 - w) * lo->b_a + w * hi->b_a);
    return;
  }
  const auto a = datasets::interpolate_pose(gt, t_ns - 50'000'000), b = datasets::interpolate_pose(gt, t_ns + 50'000'000);
  if (a && b) imu.v_G_I = (b->translation() - a->translation()) / 0.1;
}

/// Sampson error (normalized units) of x1 <-> x0 under E, x1^T E x0 = 0.
double sampson(const Eigen::Matrix3d& E, const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) {
  const Eigen::Vector3d a = x0.homogeneous(), b = x1.homogeneous();
  const Eigen::Vector3d Ea = E * a, Etb = E.transpose() * b;
  return std::abs(b.dot(Ea)) / std::sqrt(Ea.x() * Ea.x() + Ea.y() * Ea.y() + Etb.x() * Etb.x() + Etb.y() * Etb.y());
}

/// The stereo check of a cam0 <-> cam1 correspondence (normalized points): Sampson error of x1 ~ T_C1_C0 x0 below
/// 2 px and a depth in cam0 and cam1 of 0.3-30 m (least squares on x1 z1 = R x0 z0 + t).
bool stereo_consistent(const Eigen::Isometry3d& T_C1_C0, double focal, const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) {
  const Eigen::Matrix3d E = vio::skew(T_C1_C0.translation()) * T_C1_C0.linear();
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = T_C1_C0.linear() * x0.homogeneous();
  A.col(1) = -x1.homogeneous();
  const Eigen::Vector2d z = A.colPivHouseholderQr().solve(-T_C1_C0.translation());
  return sampson(E, x0, x1) * focal < 2.0 && z.x() > 0.3 && z.y() > 0.3 && z.x() < 30.0;
}

struct CameraRun {
  std::vector<datasets::EurocImage> images;    ///< of the window
  std::vector<frontend::FrameTracks> tracks;   ///< per image
  std::vector<cv::Mat> kept;                   ///< the images, while a stereo partner may need them
  CameraTrackStats stats;
};

}  // namespace

bool is_asl_dataset(const std::string& directory) {
  std::error_code ec;
  fs::path root(directory);
  if (fs::is_directory(root / "mav0", ec)) root /= "mav0";
  return fs::is_regular_file(root / "cam0" / "data.csv", ec) && fs::is_regular_file(root / "imu0" / "data.csv", ec);
}

AslInput make_asl_input(const std::string& directory, const AslOptions& options,
                        const std::function<void(int, int)>& progress) {
  const auto wall0 = Clock::now();
  datasets::EurocOptions eo;
  eo.ground_truth = options.ground_truth;
  eo.camera_calibration = options.camera_calibration;
  eo.skip_missing_images = true;
  AslInput in;
  in.sequence = datasets::read_euroc(directory, eo);
  const auto& seq = in.sequence;
  if (seq.ground_truth.empty()) {
    throw datasets::DatasetError(seq.root + "/state_groundtruth_estimate0/data.csv", 0,
                                 "no ground truth (nor mocap0/data.csv): give one (--ground-truth CSV, EuRoC or TUM VI "
                                 "format); the filter starts from it and is evaluated against it");
  }
  if (options.two_robots && seq.cameras.size() < 2) {
    throw datasets::DatasetError(seq.root + "/cam1/data.csv", 0, "missing: two robots need cam0 and cam1");
  }
  if (!(options.start_s >= 0.0) || !(options.duration_s >= 0.0)) {
    throw std::invalid_argument("the window's start and duration must be >= 0");
  }
  const auto& cam0 = seq.cameras[0];
  if (cam0.images.empty()) throw datasets::DatasetError(seq.root + "/cam0/data.csv", 0, "no images");
  const std::int64_t first_ns = cam0.images.front().t_ns;
  const std::int64_t begin_ns = first_ns + static_cast<std::int64_t>(std::llround(options.start_s * 1e9));
  const std::int64_t end_ns = options.duration_s > 0 ? begin_ns + static_cast<std::int64_t>(std::llround(options.duration_s * 1e9))
                                                     : INT64_MAX;
  const int robots = options.two_robots ? 2 : 1;

  // The cameras' images of the window; cam1's only at cam0's stamps (a stereo pair), so both robots image together.
  std::vector<CameraRun> cams(static_cast<std::size_t>(robots));
  for (const auto& im : cam0.images)
    if (im.t_ns >= begin_ns && im.t_ns <= end_ns) cams[0].images.push_back(im);
  if (cams[0].images.size() < 2) {
    throw datasets::DatasetError(seq.root + "/cam0/data.csv", 0,
                                 "fewer than 2 images in the window (start " + std::to_string(options.start_s) +
                                 " s, duration " + std::to_string(options.duration_s) + " s)");
  }
  if (robots == 2) {
    std::map<std::int64_t, const datasets::EurocImage*> c1;
    for (const auto& im : seq.cameras[1].images) c1[im.t_ns] = &im;
    std::vector<datasets::EurocImage> paired0;
    for (const auto& im : cams[0].images) {
      auto it = c1.find(im.t_ns);
      if (it == c1.end()) continue;  // no stereo partner: both robots skip the stamp
      paired0.push_back(im);
      cams[1].images.push_back(*it->second);
    }
    if (paired0.size() < 2) throw datasets::DatasetError(seq.root + "/cam1/data.csv", 0, "fewer than 2 images at cam0's stamps");
    cams[0].images = std::move(paired0);
  }
  in.t0_ns = cams[0].images.front().t_ns;

  // Front end, camera by camera (one tracker each), matching every stereo pair.
  const int total = robots * static_cast<int>(cams[0].images.size());
  int done = 0;
  const Eigen::Isometry3d T_B_I(seq.imu.T_B_S);
  for (int r = 0; r < robots; ++r) {
    auto& c = cams[static_cast<std::size_t>(r)];
    const auto& calib = seq.cameras[static_cast<std::size_t>(r)].calib;
    frontend::TrackerOptions to = options.tracker;
    if (r == 1) to.first_id += kSecondCameraIds;
    frontend::FeatureTracker tracker(frontend::camera_of(calib), to);
    std::vector<double> ms;
    double read_ms = 0.0;
    std::set<std::uint64_t> ids;
    long observations = 0;
    for (const auto& im : c.images) {
      const auto t_read = Clock::now();
      cv::Mat image = read_gray(im);
      read_ms += ms_since(t_read);
      try {
        c.tracks.push_back(tracker.track(image));
      } catch (const std::invalid_argument& e) {
        throw datasets::DatasetError(im.path, 0, e.what());
      }
      ms.push_back(c.tracks.back().times.total_ms());
      for (const auto& f : c.tracks.back().features) ids.insert(f.id);
      observations += static_cast<long>(c.tracks.back().features.size());
      if (robots == 2) c.kept.push_back(std::move(image));
      if (progress) progress(++done, total);
    }
    auto& s = c.stats;
    s.camera = seq.cameras[static_cast<std::size_t>(r)].name;
    s.frames = static_cast<int>(c.images.size());
    s.features_per_frame = static_cast<double>(observations) / s.frames;
    s.track_ids = static_cast<long>(ids.size());
    s.mean_track_length = ids.empty() ? 0.0 : static_cast<double>(observations) / static_cast<double>(ids.size());
    s.ms_p50 = percentile(ms, 0.5);
    s.ms_p95 = percentile(ms, 0.95);
    s.imread_ms = read_ms / s.frames;
  }

  // cam1's tracks renamed to the cam0 tracks they are matched with (the header's rule).
  std::map<std::uint64_t, std::uint64_t> rename;  // cam1 id -> cam0 id
  if (robots == 2) {
    const auto& cal0 = seq.cameras[0].calib;
    const auto& cal1 = seq.cameras[1].calib;
    const frontend::CrossMatcher matcher(options.matcher);
    const frontend::Camera k0 = frontend::camera_of(cal0), k1 = frontend::camera_of(cal1);
    const Eigen::Isometry3d T_C1_C0 = Eigen::Isometry3d(cal1.T_B_C).inverse() * Eigen::Isometry3d(cal0.T_B_C);
    const double focal = 0.5 * (k0.focal() + k1.focal());
    CrossMatchStats st;
    std::map<std::pair<std::uint64_t, std::uint64_t>, int> votes;  // (cam1 id, cam0 id)
    std::vector<double> ms;
    for (std::size_t k = 0; k < cams[0].images.size(); ++k) {
      const auto& f0 = cams[0].tracks[k].features;
      const auto& f1 = cams[1].tracks[k].features;
      const auto m = matcher.match_images(cams[0].kept[k], k0, f0, cams[1].kept[k], k1, f1);
      ms.push_back(m.describe_ms + m.match_ms + m.ransac_ms);
      ++st.pairs;
      st.candidates += m.candidates;
      std::map<std::uint64_t, Eigen::Vector2d> n0, n1;
      for (const auto& f : f0) n0[f.id] = f.normalized;
      for (const auto& f : f1) n1[f.id] = f.normalized;
      for (const auto& c : m.matches) {
        ++st.matches;
        if (stereo_consistent(T_C1_C0, focal, n0.at(c.id_a), n1.at(c.id_b))) ++st.consistent;
        ++votes[{c.id_b, c.id_a}];
      }
    }
    for (auto& c : cams) c.kept.clear();
    // Each cam1 track: the cam0 id with the most votes (ties: the lower id); each cam0 id to the cam1 track with the
    // most votes for it (ties: the lower cam1 id).
    std::map<std::uint64_t, std::pair<int, std::uint64_t>> best1;  // cam1 id -> (votes, cam0 id)
    for (const auto& [key, n] : votes) {
      if (n < options.min_association_votes) continue;
      auto& b = best1[key.first];
      if (n > b.first) b = {n, key.second};
    }
    std::map<std::uint64_t, std::pair<int, std::uint64_t>> owner0;  // cam0 id -> (votes, cam1 id)
    for (const auto& [id1, b] : best1) {
      auto it = owner0.find(b.second);
      if (it == owner0.end() || b.first > it->second.first) owner0[b.second] = {b.first, id1};
    }
    for (const auto& [id0, o] : owner0) rename[o.second] = id0;
    st.associations = static_cast<long>(rename.size());
    for (std::size_t k = 0; k < cams[0].images.size(); ++k) {
      std::map<std::uint64_t, Eigen::Vector2d> n0;
      for (const auto& f : cams[0].tracks[k].features) n0[f.id] = f.normalized;
      for (const auto& f : cams[1].tracks[k].features) {
        auto it = rename.find(f.id);
        if (it == rename.end()) continue;
        auto j = n0.find(it->second);
        if (j == n0.end()) continue;
        ++st.association_observations;
        if (stereo_consistent(T_C1_C0, focal, j->second, f.normalized)) ++st.association_consistent;
      }
    }
    st.ms_p50 = percentile(ms, 0.5);
    st.ms_p95 = percentile(ms, 0.95);
    in.cross = st;
  }

  // The run input: both robots on the body's IMU, each with its camera, from the ground truth at the first image.
  const auto seconds = [&](std::int64_t t_ns) { return static_cast<double>(t_ns - in.t0_ns) * 1e-9; };
  std::vector<vio::ImuSample> imu;
  for (const auto& s : seq.imu.samples) {
    if (s.t_ns < in.t0_ns) continue;
    if (s.t_ns > cams[0].images.back().t_ns + 1'000'000'000) break;  // 1 s past the last image is plenty
    vio::ImuSample x;
    x.t = seconds(s.t_ns);
    x.w_m = s.w_S;
    x.a_m = s.a_S;
    imu.push_back(x);
  }
  vio::VioOptions vo;
  vo.noise.sigma_g = seq.imu.gyroscope_noise_density > 0 ? seq.imu.gyroscope_noise_density : vo.noise.sigma_g;
  vo.noise.sigma_wg = seq.imu.gyroscope_random_walk > 0 ? seq.imu.gyroscope_random_walk : vo.noise.sigma_wg;
  vo.noise.sigma_a = seq.imu.accelerometer_noise_density > 0 ? seq.imu.accelerometer_noise_density : vo.noise.sigma_a;
  vo.noise.sigma_wa = seq.imu.accelerometer_random_walk > 0 ? seq.imu.accelerometer_random_walk : vo.noise.sigma_wa;
  vo.max_clones = options.max_clones;
  vo.msckf.pixel_sigma = options.pixel_sigma;
  vo.msckf.use_fej = true;
  vo.zupt.enabled = options.zupt;

  const std::int64_t init_ns = in.t0_ns;
  const Eigen::Isometry3d T_W_I = truth_at(seq, init_ns) * T_B_I;
  vio::ImuState imu0;
  imu0.q_I_G = vio::rot_to_jpl(T_W_I.linear().transpose());
  imu0.p_G_I = T_W_I.translation();
  truth_rates(seq, init_ns, T_B_I.linear(), imu0);

  for (int r = 0; r < robots; ++r) {
    const int id = r + 1;
    const auto& c = cams[static_cast<std::size_t>(r)];
    const auto& calib = seq.cameras[static_cast<std::size_t>(r)].calib;
    // Camera extrinsics relative to the IMU: T_I_C = T_B_I^-1 T_B_C; coopnav holds R_C_I and p_C_I (IMU in C).
    const Eigen::Isometry3d T_I_C = T_B_I.inverse() * Eigen::Isometry3d(calib.T_B_C);
    const Eigen::Isometry3d T_C_I = T_I_C.inverse();
    vio::CameraCalib cc;
    cc.t_offset = 0.0;
    cc.q_C_I = vio::rot_to_jpl(T_C_I.linear());
    cc.p_C_I = T_C_I.translation();
    cc.model = calib.model;
    cc.zeta = calib.zeta;
    cc.width = calib.width;
    cc.height = calib.height;
    vio::State s(seconds(init_ns), imu0, {cc}, {vio::CameraOptions{false, false, false}});
    s.imu_fej = s.imu;
    s.P.setZero();
    const auto var = [&](int i, double sigma) {
      for (int k = 0; k < 3; ++k) s.P(i + k, i + k) = sigma * sigma;
    };
    var(vio::State::kTheta, options.sigma_theta);
    var(vio::State::kPos, options.sigma_pos);
    var(vio::State::kVel, options.sigma_vel);
    var(vio::State::kBg, options.sigma_bg);
    var(vio::State::kBa, options.sigma_ba);
    const auto e0 = protocol::imu_estimate(s, 0);
    in.run.robots.push_back({id, nullptr, e0.x, e0.P});
    in.run.vio_robots.emplace(id, data::VioRobot{id, s, vo});
    in.run.team.members.push_back({id, vio::State::kImuSize});
    in.run.description.state_dims[static_cast<std::uint32_t>(id)] = vio::State::kImuSize;
    in.initial_ns.push_back(init_ns);
    in.camera_of[id] = c.stats.camera;
    in.tracks.push_back(c.stats);
    auto& frames = in.run.frames[id];
    auto& stamps = in.frame_ns[id];
    std::size_t next = 0;
    for (std::size_t k = 0; k < c.images.size(); ++k) {
      data::VisualInertialFrame f;
      f.image = frontend::FeatureTracker::to_camera_frame(c.tracks[k], seconds(c.images[k].t_ns), 0);
      if (r == 1) {
        for (auto& o : f.image.observations) {
          auto it = rename.find(o.id);
          if (it != rename.end()) o.id = it->second;
        }
        std::sort(f.image.observations.begin(), f.image.observations.end(),
                  [](const vio::FeatureObservation& a, const vio::FeatureObservation& b) { return a.id < b.id; });
      }
      const bool last = k + 1 == c.images.size();
      while (next < imu.size() && (last || imu[next].t <= f.image.t_cam + vio_sim::kStreamImuArrival)) {
        f.imu.push_back(imu[next++]);
      }
      frames.push_back(std::move(f));
      stamps.push_back(c.images[k].t_ns);
    }
  }
  in.front_end_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return in;
}

}  // namespace coopnav::asl

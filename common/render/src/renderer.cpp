#include "coopnav/render/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "coopnav/models/random.hpp"
#include "coopnav/vio/camera_model.hpp"
#include "coopnav/vio/quat.hpp"

namespace coopnav::render {

namespace {

// Random streams of the renderer (models::Rng(seed, key, stream)); distinct from the simulator's (101-104).
constexpr std::uint64_t kTextureStream = 201, kBackgroundStream = 202, kNoiseStream = 203;

constexpr double kPi = 3.14159265358979323846;

// Texture radii, in units of the disk radius (see the header comment).
constexpr double kCoreEnd = 0.55;    // the corner is alone inside this radius
constexpr double kCornerFade = 1.0;  // corner contrast is 0 from here on
constexpr double kRingIn0 = 0.55, kRingIn1 = 0.75, kRingOut0 = 0.85, kRingOut1 = 1.0;  // value-noise ring
constexpr double kOpaqueEnd = 0.8;   // opacity falls from 1 to 0 over [kOpaqueEnd, 1]
constexpr int kGrid = 4;             // value-noise lattice, kGrid x kGrid over [-1, 1]^2 (long waves: few corners)

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
// 1 at x <= e0, 0 at x >= e1, raised cosine between.
double cosine_fall(double e0, double e1, double x) {
  if (x <= e0) return 1.0;
  if (x >= e1) return 0.0;
  return 0.5 * (1.0 + std::cos(kPi * (x - e0) / (e1 - e0)));
}
// A unit step at 0 box-filtered over one pixel: x in pixels from the edge.
double ramp(double x) { return std::clamp(0.5 + x, 0.0, 1.0); }

struct Texture {
  Eigen::Vector2d n1, n2;    // inward normals of the corner wedge's edges: the wedge is n1.x > 0 and n2.x > 0
  double level = 128.0;      // mean grey level of the disk
  double contrast = 128.0;   // signed step across the wedge's edges
  double ring_amp = 40.0;
  std::array<double, kGrid * kGrid> grid{};
};

// An obtuse wedge: FAST (9 of 16 contiguous) puts its keypoint on the apex of a 135-degree corner more tightly
// than on a 90-degree one (measured with OpenCV's FAST on box-filtered wedges: 95 % vs 32 % within 1.5 px).
constexpr double kWedge = 135.0 * kPi / 180.0;

Texture make_texture(std::uint64_t seed, std::size_t id, double mean) {
  models::Rng rng(seed, static_cast<std::uint64_t>(id), kTextureStream);
  Texture t;
  const double bisector = rng.uniform(0.0, 2.0 * kPi);
  const double th1 = bisector - 0.5 * kWedge, th2 = bisector + 0.5 * kWedge;  // edge directions
  t.n1 = Eigen::Vector2d(-std::sin(th1), std::cos(th1));
  t.n2 = Eigen::Vector2d(std::sin(th2), -std::cos(th2));
  t.level = mean + rng.uniform(-20.0, 20.0);
  t.contrast = (rng.bernoulli(0.5) ? 1.0 : -1.0) * rng.uniform(110.0, 150.0);
  t.ring_amp = rng.uniform(45.0, 65.0);
  for (auto& g : t.grid) g = rng.uniform(-1.0, 1.0);
  return t;
}

// Smooth value noise in [-1, 1] at texture point (a, b) in [-1, 1]^2.
double value_noise(const Texture& t, double a, double b) {
  const double gx = std::clamp((a + 1.0) * 0.5 * (kGrid - 1), 0.0, kGrid - 1.0);
  const double gy = std::clamp((b + 1.0) * 0.5 * (kGrid - 1), 0.0, kGrid - 1.0);
  const int ix = std::min(static_cast<int>(gx), kGrid - 2), iy = std::min(static_cast<int>(gy), kGrid - 2);
  const double fx = smoothstep(0.0, 1.0, gx - ix), fy = smoothstep(0.0, 1.0, gy - iy);
  const double* g = t.grid.data() + iy * kGrid + ix;
  const double top = g[0] + fx * (g[1] - g[0]);
  const double bot = g[kGrid] + fx * (g[kGrid + 1] - g[kGrid]);
  return top + fy * (bot - top);
}

// Grey level and opacity of texture t at (a, b), r = |(a, b)| < 1; w1, w2: texture units per pixel across the
// wedge's edges (the pre-filter width).
void shade(const Texture& t, double a, double b, double r, double w1, double w2, double& grey, double& alpha) {
  const double mask = ramp((t.n1.x() * a + t.n1.y() * b) / w1) * ramp((t.n2.x() * a + t.n2.y() * b) / w2);
  grey = t.level + cosine_fall(kCoreEnd, kCornerFade, r) * t.contrast * (mask - kWedge / (2.0 * kPi));
  if (r > kRingIn0) {
    const double ring = smoothstep(kRingIn0, kRingIn1, r) * (1.0 - smoothstep(kRingOut0, kRingOut1, r));
    grey += ring * t.ring_amp * value_noise(t, a, b);
  }
  alpha = cosine_fall(kOpaqueEnd, 1.0, r);
}

// Gauss-Newton inverse of distort() from a guess (the neighbour pixel's answer: two or three steps).
bool invert_distortion(const vio::CameraCalib& c, const Eigen::Vector2d& pixel, Eigen::Vector2d& uv) {
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d e = vio::distort(c.model, c.zeta, uv, &J) - pixel;
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    const Eigen::Vector2d step = J.inverse() * e;
    uv -= step;
    if (step.squaredNorm() < 1e-26) break;
  }
  return uv.allFinite() && (vio::distort(c.model, c.zeta, uv) - pixel).norm() < 1e-6;
}

// First radius at which distort() stops being one-to-one (radial fold or sign change of det J) over 32
// directions, capped at 5 (79 degrees off axis).
double fold_radius(const vio::CameraCalib& c) {
  double r_fold = 5.0;
  for (int k = 0; k < 32; ++k) {
    const Eigen::Vector2d dir(std::cos(2.0 * kPi * k / 32.0), std::sin(2.0 * kPi * k / 32.0));
    double prev = 0.0;
    for (double r = 0.002; r < r_fold; r += 0.002) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d z = vio::distort(c.model, c.zeta, r * dir, &J);
      const double rho = std::hypot((z.x() - c.zeta(2)) / c.zeta(0), (z.y() - c.zeta(3)) / c.zeta(1));
      if (!(rho > prev) || !(J.determinant() > 0.0)) {
        r_fold = r;
        break;
      }
      prev = rho;
    }
  }
  return r_fold;
}

}  // namespace

CameraPose camera_pose(const vio::JplQuat& q_I_G, const Eigen::Vector3d& p_G_I, const vio::CameraCalib& calib) {
  CameraPose p;
  p.R_C_G = vio::jpl_to_rot(calib.q_C_I) * vio::jpl_to_rot(q_I_G);
  // C_p_f = R_C_I R_I_G (G_p_f - G_p_I) + C_p_I = R_C_G (G_p_f - p_G_C)  =>  p_G_C = G_p_I - R_C_G^T C_p_I   (9)
  p.p_G_C = p_G_I - p.R_C_G.transpose() * calib.p_C_I;
  return p;
}

double patch_size_for(const vio::CameraCalib& calib, double depth, double pixels) {
  const double f = 0.5 * (calib.zeta(0) + calib.zeta(1));
  if (!(depth > 0.0) || !(pixels > 0.0) || !(f > 0.0) || !std::isfinite(depth * pixels * f))
    throw std::invalid_argument("patch_size_for: depth, pixels and the focal lengths must be positive and finite");
  return pixels * depth / f;
}

Renderer::Renderer(const vio::CameraCalib& calib, const RenderOptions& options) : calib_(calib), options_(options) {
  const auto& z = calib_.zeta;
  if (calib_.width <= 0 || calib_.height <= 0)
    throw std::invalid_argument("Renderer: image size must be positive, got " + std::to_string(calib_.width) + "x" +
                                std::to_string(calib_.height));
  if (!z.allFinite() || !(z(0) > 0.0) || !(z(1) > 0.0))
    throw std::invalid_argument("Renderer: intrinsics must be finite with positive focal lengths");
  if (!(options_.noise_sigma >= 0.0) || !std::isfinite(options_.noise_sigma))
    throw std::invalid_argument("Renderer: noise_sigma must be finite and >= 0");
  if (!(options_.near_clip > 0.0) || !(options_.core_radius_px >= 0.0) || !std::isfinite(options_.background_mean) ||
      !std::isfinite(options_.background_contrast) || !std::isfinite(options_.core_radius_px))
    throw std::invalid_argument("Renderer: near_clip must be > 0, core_radius_px >= 0, background finite");
  patch_size_ = options_.patch_size > 0.0 ? options_.patch_size
                                          : patch_size_for(calib_, options_.patch_depth, options_.patch_px);
  if (!std::isfinite(patch_size_)) throw std::invalid_argument("Renderer: patch size must be finite");

  uv_valid_ = 0.98 * fold_radius(calib_);
  const int W = calib_.width, H = calib_.height;
  ray_u_.assign(static_cast<std::size_t>(W) * H, std::numeric_limits<float>::quiet_NaN());
  ray_v_ = ray_u_;
  Eigen::Vector2d row_start = vio::undistort(calib_.model, calib_.zeta, Eigen::Vector2d(0.0, 0.0));
  {
    // Start from the image centre's inverse, which converges for any usual distortion.
    Eigen::Vector2d c = vio::undistort(calib_.model, calib_.zeta, Eigen::Vector2d(z(2), z(3)));
    if (!invert_distortion(calib_, Eigen::Vector2d(z(2), z(3)), c))
      throw std::invalid_argument("Renderer: the distortion cannot be inverted at the principal point");
    // Walk from the centre to pixel (0, 0) so the first guess is a continuation, not a jump past a fold.
    Eigen::Vector2d uv = c;
    const int n = 64;
    bool ok = true;
    for (int i = 1; i <= n && ok; ++i) {
      const double s = static_cast<double>(i) / n;
      ok = invert_distortion(calib_, Eigen::Vector2d(z(2) * (1.0 - s), z(3) * (1.0 - s)), uv);
    }
    if (ok) row_start = uv;
  }
  double tan_fov = 0.0;
  for (int y = 0; y < H; ++y) {
    Eigen::Vector2d uv = row_start;
    bool have = true;
    for (int x = 0; x < W; ++x) {
      if (!have) uv = vio::undistort(calib_.model, calib_.zeta, Eigen::Vector2d(x, y));
      have = invert_distortion(calib_, Eigen::Vector2d(x, y), uv) && uv.norm() < uv_valid_;
      if (x == 0 && have) row_start = uv;
      if (!have) continue;
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      ray_u_[i] = static_cast<float>(uv.x());
      ray_v_[i] = static_cast<float>(uv.y());
      tan_fov = std::max(tan_fov, uv.norm());
    }
  }
  tan_fov_ = tan_fov;
}

RenderedImage Renderer::render(const std::vector<Eigen::Vector3d>& map, const std::vector<Eigen::Vector3d>& normals,
                               const CameraPose& pose, std::uint64_t noise_stream) const {
  if (!normals.empty() && normals.size() != map.size())
    throw std::invalid_argument("Renderer::render: " + std::to_string(normals.size()) + " normals for " +
                                std::to_string(map.size()) + " map points");
  for (std::size_t id = 0; id < normals.size(); ++id)
    if (!normals[id].allFinite() || std::abs(normals[id].norm() - 1.0) > 1e-6)
      throw std::invalid_argument("Renderer::render: normal " + std::to_string(id) + " is not a unit vector");
  if (!pose.R_C_G.allFinite() || !pose.p_G_C.allFinite())
    throw std::invalid_argument("Renderer::render: the pose is not finite");
  if ((pose.R_C_G.transpose() * pose.R_C_G - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      pose.R_C_G.determinant() < 0.0)
    throw std::invalid_argument("Renderer::render: R_C_G is not a rotation");
  const int W = calib_.width, H = calib_.height;
  const std::size_t N = static_cast<std::size_t>(W) * H;
  const double R = 0.5 * patch_size_;  // disk radius, m
  const Eigen::Matrix3d& R_C_G = pose.R_C_G;
  const Eigen::Vector3d up_C = R_C_G * Eigen::Vector3d::UnitZ(), alt_C = R_C_G * Eigen::Vector3d::UnitX();
  const double cos_fov = std::cos(std::atan(tan_fov_));

  struct Disk {
    std::size_t id;
    double rho;                // distance camera centre -> point
    Eigen::Vector3d c, n, e1, e2;  // centre, normal (towards this camera), texture axes; camera frame
    double n_c, e1_c, e2_c;        // n.c, e1.c, e2.c
    Texture tex;
    double w1, w2;             // texture units per pixel across the wedge's edges
    int x0, x1, y0, y1;        // pixel box, inclusive
    int truth = -1;            // index in the truth list
  };
  std::vector<Disk> disks;
  RenderedImage out;
  for (std::size_t id = 0; id < map.size(); ++id) {
    if (!map[id].allFinite())
      throw std::invalid_argument("Renderer::render: map point " + std::to_string(id) + " is not finite");
    const Eigen::Vector3d c = R_C_G * (map[id] - pose.p_G_C);
    if (c.z() < options_.near_clip) continue;
    Disk d;
    d.id = id;
    d.c = c;
    d.rho = c.norm();
    // Cull disks entirely outside the field of view (cone of half-angle atan(tan_fov_)).
    const double ang = std::acos(std::clamp(c.z() / d.rho, -1.0, 1.0)) - std::asin(std::min(1.0, R / d.rho));
    if (ang > 0.0 && std::cos(ang) < cos_fov - 1e-3) continue;
    // Plane normal: the given one (fixed in the world), else towards this camera (a billboard). Texture axes:
    // e2 = world "down" in the plane, e1 = n x e2 (right-handed as seen from the side n points to).
    const Eigen::Vector3d n = normals.empty() ? Eigen::Vector3d(-c / d.rho) : Eigen::Vector3d(R_C_G * normals[id]);
    Eigen::Vector3d down = -(up_C - up_C.dot(n) * n);
    if (down.norm() < 1e-6) down = -(alt_C - alt_C.dot(n) * n);  // a plane facing straight up or down
    d.e2 = down.normalized();
    d.e1 = n.cross(d.e2);
    d.n = n.dot(c) < 0.0 ? n : Eigen::Vector3d(-n);  // seen from behind: the mirrored texture (two-sided disks)
    d.n_c = d.n.dot(c), d.e1_c = d.e1.dot(c), d.e2_c = d.e2.dot(c);
    const double incidence = std::acos(std::clamp(-d.n_c / d.rho, -1.0, 1.0));

    const Eigen::Vector2d uv = c.head<2>() / c.z();
    const double f = 0.5 * (calib_.zeta(0) + calib_.zeta(1));
    d.tex = make_texture(options_.texture_seed, id, options_.background_mean);
    d.w1 = d.w2 = d.rho / (R * f);  // fallback pre-filter width: the pinhole scale
    if (uv.norm() < uv_valid_) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d px = vio::distort(calib_.model, calib_.zeta, uv, &J);
      // d uv / d a for the point c + a R e1 (and b, e2): the pixels per texture unit at the centre.
      auto d_uv = [&](const Eigen::Vector3d& e) -> Eigen::Vector2d {
        return Eigen::Vector2d(R * (e.x() * c.z() - c.x() * e.z()), R * (e.y() * c.z() - c.y() * e.z())) /
               (c.z() * c.z());
      };
      Eigen::Matrix2d M;
      M.col(0) = J * d_uv(d.e1);
      M.col(1) = J * d_uv(d.e2);
      if (std::abs(M.determinant()) > 1e-12) {
        // n^T M^-1 = d (n.(a, b)) / d pixel; its 1-norm is the extent of a pixel across that edge.
        const Eigen::Matrix2d Minv = M.inverse();
        d.w1 = (d.tex.n1.transpose() * Minv).cwiseAbs().sum();
        d.w2 = (d.tex.n2.transpose() * Minv).cwiseAbs().sum();
      }
      if (px.x() >= 0.0 && px.y() >= 0.0 && px.x() < W && px.y() < H) {
        PointTruth t;
        t.id = id;
        t.pixel = px;
        t.depth = c.z();
        t.radius_px = 0.5 * (M.col(0).norm() + M.col(1).norm());
        t.incidence_deg = incidence * 180.0 / kPi;
        d.truth = static_cast<int>(out.points.size());
        out.points.push_back(t);
      }
    }
    // Pixel box from 16 rim points; a rim outside the one-to-one region of distort() gets the whole image.
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
    bool whole = false;
    for (int k = 0; k < 16 && !whole; ++k) {
      const double th = 2.0 * kPi * k / 16.0;
      const Eigen::Vector3d q = c + R * (std::cos(th) * d.e1 + std::sin(th) * d.e2);
      if (q.z() <= 1e-9 || (q.head<2>() / q.z()).norm() >= uv_valid_) {
        whole = true;
        break;
      }
      const Eigen::Vector2d px = vio::distort(calib_.model, calib_.zeta, q.head<2>() / q.z());
      xmin = std::min(xmin, px.x());
      xmax = std::max(xmax, px.x());
      ymin = std::min(ymin, px.y());
      ymax = std::max(ymax, px.y());
    }
    if (whole) {
      d.x0 = 0, d.y0 = 0, d.x1 = W - 1, d.y1 = H - 1;
    } else {
      // Between rim samples the outline bulges out by at most 2% of its size (1 - cos(pi / 16)).
      const double margin = 1.5 + 0.03 * std::max(xmax - xmin, ymax - ymin);
      d.x0 = static_cast<int>(std::floor(std::max(0.0, xmin - margin)));
      d.y0 = static_cast<int>(std::floor(std::max(0.0, ymin - margin)));
      d.x1 = static_cast<int>(std::ceil(std::min(W - 1.0, xmax + margin)));
      d.y1 = static_cast<int>(std::ceil(std::min(H - 1.0, ymax + margin)));
      if (d.x0 > d.x1 || d.y0 > d.y1) continue;
    }
    disks.push_back(d);
  }
  // Front to back: accumulated grey and remaining transmittance per pixel ("under" compositing).
  std::sort(disks.begin(), disks.end(),
            [](const Disk& a, const Disk& b) { return a.rho != b.rho ? a.rho < b.rho : a.id < b.id; });
  std::vector<float> acc(N, 0.0f), trans(N, 1.0f);
  const double core = options_.core_radius_px;
  for (const Disk& d : disks) {
    if (d.truth >= 0) {
      // How much nearer disks hide this point: lowest transmittance on the core disk, and at the centre.
      PointTruth& t = out.points[static_cast<std::size_t>(d.truth)];
      const int cx = static_cast<int>(std::lround(t.pixel.x())), cy = static_cast<int>(std::lround(t.pixel.y()));
      const int rr = static_cast<int>(std::ceil(core));
      double vmin = 1.0;
      for (int y = std::max(0, cy - rr); y <= std::min(H - 1, cy + rr); ++y)
        for (int x = std::max(0, cx - rr); x <= std::min(W - 1, cx + rr); ++x) {
          const bool centre_pixel = (x == std::min(cx, W - 1) && y == std::min(cy, H - 1));
          if (!centre_pixel && std::hypot(x - t.pixel.x(), y - t.pixel.y()) > core) continue;
          vmin = std::min(vmin, static_cast<double>(trans[static_cast<std::size_t>(y) * W + x]));
        }
      const int xc = std::min(cx, W - 1), yc = std::min(cy, H - 1);
      const double centre = trans[static_cast<std::size_t>(yc) * W + xc];
      t.visible_fraction = vmin;
      t.visibility = centre < 0.5   ? Visibility::kOccluded
                     : vmin < 0.99 ? Visibility::kPartlyOccluded
                                   : Visibility::kVisible;
    }
    const double inv_R = 1.0 / R;
    for (int y = d.y0; y <= d.y1; ++y) {
      for (int x = d.x0; x <= d.x1; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        float& T = trans[i];
        if (T < 1e-4f) continue;
        const double u = ray_u_[i], v = ray_v_[i];
        if (std::isnan(u)) continue;
        // Ray (u, v, 1) meets the plane n.X = n.c (n.c < 0: n faces the camera) at X = s (u, v, 1), s > 0.
        const double nd = d.n.x() * u + d.n.y() * v + d.n.z();
        if (nd >= -1e-12) continue;
        const double s = d.n_c / nd;
        const double a = (s * (d.e1.x() * u + d.e1.y() * v + d.e1.z()) - d.e1_c) * inv_R;
        const double b = (s * (d.e2.x() * u + d.e2.y() * v + d.e2.z()) - d.e2_c) * inv_R;
        const double r2 = a * a + b * b;
        if (r2 >= 1.0) continue;
        double grey, alpha;
        shade(d.tex, a, b, std::sqrt(r2), d.w1, d.w2, grey, alpha);
        acc[i] += static_cast<float>(T * alpha * grey);
        T = static_cast<float>(T * (1.0 - alpha));
      }
    }
  }

  // Background at infinity: a few long waves over the world direction of the ray, evaluated on a coarse grid
  // and interpolated (its gradient is below 1 grey level per pixel, so it makes no corners).
  models::Rng rng_bg(options_.texture_seed, 0, kBackgroundStream);
  struct Wave {
    Eigen::Vector3d k;
    double phase;
  };
  std::array<Wave, 3> waves;
  for (auto& w : waves) {
    Eigen::Vector3d dir(rng_bg.normal(), rng_bg.normal(), rng_bg.normal());
    w.k = rng_bg.uniform(2.0, 5.0) * dir.normalized();
    w.phase = rng_bg.uniform(0.0, 2.0 * kPi);
  }
  const Eigen::Matrix3d R_G_C = R_C_G.transpose();
  constexpr int kStep = 8;
  const int GW = (W - 1) / kStep + 2, GH = (H - 1) / kStep + 2;
  std::vector<double> grid(static_cast<std::size_t>(GW) * GH, options_.background_mean);
  if (options_.background_contrast != 0.0) {
    for (int gy = 0; gy < GH; ++gy)
      for (int gx = 0; gx < GW; ++gx) {
        // Grid nodes beyond the image use the pinhole ray; they only interpolate the last pixels.
        const double px = std::min(gx * kStep, W - 1), py = std::min(gy * kStep, H - 1);
        const std::size_t i = static_cast<std::size_t>(py) * W + static_cast<std::size_t>(px);
        Eigen::Vector3d ray(ray_u_[i], ray_v_[i], 1.0);
        if (std::isnan(ray.x())) ray << (px - calib_.zeta(2)) / calib_.zeta(0), (py - calib_.zeta(3)) / calib_.zeta(1), 1.0;
        const Eigen::Vector3d dir = R_G_C * ray.normalized();
        double s = 0.0;
        for (const auto& w : waves) s += std::cos(w.k.dot(dir) + w.phase);
        grid[static_cast<std::size_t>(gy) * GW + gx] =
            options_.background_mean + options_.background_contrast * s / static_cast<double>(waves.size());
      }
  }

  models::Rng rng_noise(options_.noise_seed, noise_stream, kNoiseStream);
  const double sigma = options_.noise_sigma;
  out.image.create(H, W, CV_8UC1);
  for (int y = 0; y < H; ++y) {
    const int gy = y / kStep;
    const double fy = static_cast<double>(y - gy * kStep) / kStep;
    const double* g0 = grid.data() + static_cast<std::size_t>(gy) * GW;
    const double* g1 = g0 + GW;
    std::uint8_t* row = out.image.ptr<std::uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      double v = acc[i];
      if (trans[i] > 0.0f) {
        const int gx = x / kStep;
        const double fx = static_cast<double>(x - gx * kStep) / kStep;
        const double top = g0[gx] + fx * (g0[gx + 1] - g0[gx]), bot = g1[gx] + fx * (g1[gx + 1] - g1[gx]);
        v += trans[i] * (top + fy * (bot - top));
      }
      if (sigma > 0.0) v += sigma * rng_noise.normal();
      row[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;  // points were appended in id order
}

}  // namespace coopnav::render

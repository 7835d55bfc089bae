#include "core/viewpoints/fibonacci_sphere.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace covplan {
namespace {

constexpr double kPhi = 1.6180339887498948482;
constexpr double kTwoPi = 2.0 * M_PI;

double Frac(double x) { return x - std::floor(x); }

}  // namespace

FibonacciSphere::FibonacciSphere(uint32_t n) : n_(n), points_(n) {
  for (uint32_t i = 0; i < n; ++i) {
    const double phi = kTwoPi * Frac(i * (kPhi - 1.0));
    const double cos_theta = 1.0 - (2.0 * i + 1.0) / n;
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    points_[i] = {std::cos(phi) * sin_theta, std::sin(phi) * sin_theta, cos_theta};
  }
  // k is at most log_{Φ²}(n·π·√5) (at the equator).
  const int k_max =
      2 + static_cast<int>(std::log(n * M_PI * std::sqrt(5.0)) / std::log(kPhi * kPhi));
  for (int k = 2; k <= k_max; ++k) {
    const double fk = std::pow(kPhi, k) / std::sqrt(5.0);
    const double f0 = std::round(fk), f1 = std::round(fk * kPhi);
    Eigen::Matrix2d b;
    b << kTwoPi * Frac((f0 + 1) * (kPhi - 1)) - kTwoPi * (kPhi - 1),
        kTwoPi * Frac((f1 + 1) * (kPhi - 1)) - kTwoPi * (kPhi - 1), -2.0 * f0 / n, -2.0 * f1 / n;
    zooms_.push_back({f0, f1, b.inverse()});
  }
}

const FibonacciSphere::Zoom& FibonacciSphere::ZoomFor(double k) const {
  const size_t i = static_cast<size_t>(std::max(0.0, k - 2.0));
  return zooms_[std::min(i, zooms_.size() - 1)];
}

uint32_t FibonacciSphere::Nearest(const Eigen::Vector3d& p) const {
  const double n = n_;
  const double phi = std::min(std::atan2(p.y(), p.x()), M_PI);
  const double cos_theta = std::clamp(p.z(), -1.0, 1.0);
  // Zoom level: which pair of Fibonacci numbers spans the local lattice at this latitude.
  static const double kLogPhi2 = std::log(kPhi * kPhi);
  const double k = std::max(
      2.0,
      std::floor(std::log(n * M_PI * std::sqrt(5.0) * (1.0 - cos_theta * cos_theta)) / kLogPhi2));
  const Zoom& zoom = ZoomFor(k);
  const double f0 = zoom.f0, f1 = zoom.f1;
  const Eigen::Vector2d c =
      (zoom.inverse_basis * Eigen::Vector2d(phi, cos_theta - (1.0 - 1.0 / n))).array().floor();
  double best = std::numeric_limits<double>::infinity();
  uint32_t best_i = 0;
  for (int s = 0; s < 4; ++s) {
    const Eigen::Vector2d corner(c.x() + (s & 1), c.y() + (s >> 1));
    // The lattice index, reflected into [0, n) where the cell reaches past a pole.
    double i = std::floor(f0 * corner.x() + f1 * corner.y());
    const double cos_i = std::clamp(1.0 - (2.0 * i + 1.0) / n, -1.0, 1.0);
    i = std::clamp(std::floor(n * (1.0 - cos_i) / 2.0), 0.0, n - 1.0);
    const uint32_t index = static_cast<uint32_t>(i);
    const double d2 = (points_[index] - p).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_i = index;
    }
  }
  return best_i;
}

uint32_t FibonacciSphere::NearestBruteForce(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  uint32_t best_i = 0;
  for (uint32_t i = 0; i < n_; ++i) {
    const double d2 = (Point(i) - p).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_i = i;
    }
  }
  return best_i;
}

}  // namespace covplan

// Spherical Fibonacci point sets and their O(1) inverse mapping (Keinert, Innmann, Sänger,
// Stamminger, "Spherical Fibonacci Mapping", ACM TOG 34(6), 2015, Listing 1): the index of
// the point nearest to a direction without searching all n points. Used for the robot
// self-occlusion mask (paper §III-C).
//
// Point i of n: phi_i = 2π·frac(i·(Φ−1)), cos θ_i = 1 − (2i + 1)/n, Φ the golden ratio.
#ifndef COVPLAN_CORE_VIEWPOINTS_FIBONACCI_SPHERE_H_
#define COVPLAN_CORE_VIEWPOINTS_FIBONACCI_SPHERE_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace covplan {

class FibonacciSphere {
 public:
  explicit FibonacciSphere(uint32_t n);

  uint32_t size() const { return n_; }
  Eigen::Vector3d Point(uint32_t i) const { return points_[i]; }
  // Nearest point to the unit direction d (Keinert et al. Listing 1, index clamped to n−1
  // at the south pole, where the listing can return n).
  uint32_t Nearest(const Eigen::Vector3d& d) const;
  // The same by checking all n points (for tests).
  uint32_t NearestBruteForce(const Eigen::Vector3d& d) const;

 private:
  // Per zoom level k: the Fibonacci pair (F_k, F_k+1) and the inverse lattice basis, so a
  // lookup needs one atan2 and one log, and no matrix inversion.
  struct Zoom {
    double f0, f1;
    Eigen::Matrix2d inverse_basis;
  };
  const Zoom& ZoomFor(double k) const;

  uint32_t n_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Zoom> zooms_;  // index k - 2
};

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_FIBONACCI_SPHERE_H_

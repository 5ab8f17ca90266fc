#pragma once
// Continuum fields from particles by coarse-graining (Goldhirsch, Granular Matter 12:239,
// 2010), with the fields as MercuryDPM's CG module defines them (Weinhart et al., Granular
// Matter 14:289, 2012). With φ a kernel that integrates to 1:
//   density            ρ(r)  = Σ_i m_i φ(r − r_i)
//   momentum           j(r)  = Σ_i m_i v_i φ(r − r_i)
//   momentum flux          Σ_i m_i v_i ⊗ v_i φ(r − r_i)   (kinetic stress = flux − j⊗j/ρ)
//   contact stress     σᶜ(r) = Σ_{pairs} f_ij ⊗ r_ij ψ_ij(r) + Σ_{wall contacts} f_ik ⊗ a_ik ψ_ik(r)
//   boundary force     t(r)  = Σ_{wall contacts} f_ik φ(r − c_ik)
// with f_ij the force on i, r_ij = r_i − r_j the branch vector, a_ik = r_i − c_ik (c_ik the
// wall contact point) and ψ the kernel integrated along the branch: ψ_ij(r) = ∫₀¹ φ(r − r_i + s r_ij) ds.
// Stresses are compression-positive (soil mechanics' sign; MercuryDPM's σ is minus these).
// With these definitions a bed at rest satisfies ∇·σ = ρg + t exactly, at every point.
//
// The kernel is a Gaussian of standard deviation w cut off at a set number of widths and
// renormalised; the branch integral is exact (an error function). Fields are sums over
// sample points: a point probe, or the pixels of a map (measure/field_map.hpp), whose points
// carry the rotation into the map's basis (r, θ, z for an axisymmetric map). Along a periodic
// axis the fields are periodic: every image of a particle's kernel and of a contact's branch
// that reaches a sample point is summed there, and a pair across the seam has the nearest
// images' branch.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <span>
#include <vector>

#include "hopperdem/geometry/periodic.hpp"
#include "hopperdem/math/vec.hpp"
#include "hopperdem/particles/particles.hpp"
#include "hopperdem/sim/engine.hpp"

namespace hopperdem {

template <int D>
using Tensor = std::array<double, D * D>;  // row-major: [α * D + β]

template <int D>
class GaussianKernel {
public:
  // `width`: the standard deviation w; `cutoff`: the support's radius, in widths.
  GaussianKernel(double width, double cutoff_widths)
      : width_(width), cutoff_(cutoff_widths * width), cutoff2_(cutoff_ * cutoff_),
        inverse_two_w2_(0.5 / (width * width)) {
    const double c = cutoff_widths;
    const double integral =
        D == 2 ? 2.0 * std::numbers::pi * width * width * (1.0 - std::exp(-0.5 * c * c))
               : std::pow(2.0 * std::numbers::pi * width * width, 1.5) *
                     (std::erf(c / std::numbers::sqrt2) -
                      std::sqrt(2.0 / std::numbers::pi) * c * std::exp(-0.5 * c * c));
    norm_ = 1.0 / integral;
  }
  double width() const { return width_; }
  double cutoff() const { return cutoff_; }
  // φ at squared distance `distance2` from its centre.
  double at(double distance2) const { return distance2 < cutoff2_ ? norm_ * std::exp(-distance2 * inverse_two_w2_) : 0.0; }
  // A branch vector b with what the integral along it needs, computed once per contact.
  struct Branch {
    Vec<D> b;
    double b2, length, scale;  // |b|², |b|, |b| / (√2 w)
  };
  Branch branch(const Vec<D>& b) const {
    const double b2 = norm2(b), length = std::sqrt(b2);
    return {b, b2, length, length / (std::numbers::sqrt2 * width_)};
  }
  // ∫₀¹ φ(p − s b) ds: the kernel centred at the sample point, along the segment from p to
  // p − b (p: a particle's position relative to the point, b its branch vector).
  double along(const Vec<D>& p, const Branch& b) const {
    const double s0 = dot(p, b.b) / b.b2;                         // the segment's nearest approach
    const double miss2 = std::max(norm2(p) - s0 * s0 * b.b2, 0.0);  // squared distance of the line
    if (miss2 >= cutoff2_) return 0.0;
    const double half = std::sqrt(cutoff2_ - miss2) / b.length;
    const double lo = std::max(0.0, s0 - half), hi = std::min(1.0, s0 + half);
    if (hi <= lo) return 0.0;
    return norm_ * std::exp(-miss2 * inverse_two_w2_) * std::sqrt(0.5 * std::numbers::pi) * width_ / b.length *
           (std::erf((hi - s0) * b.scale) - std::erf((lo - s0) * b.scale));
  }

private:
  double width_, cutoff_, cutoff2_, inverse_two_w2_, norm_ = 0;
};

// Where a field is sampled: a position, the pixel it belongs to with its share of it, and
// the rotation about the vertical axis into the pixel's basis (3D: e_r = (cos, sin, 0)).
template <int D>
struct SamplePoint {
  Vec<D> position;
  std::uint32_t pixel;
  double weight = 1.0;
  double cos = 1.0, sin = 0.0;
};

// The sums of one pixel, in its basis. `samples` snapshots added: divide by it for the
// time average.
template <int D>
struct CgSums {
  double density = 0;
  double fines_density = 0;  // of a mixture's fines species (CoarseGrainer's), else 0
  Vec<D> momentum{};
  Tensor<D> momentum_flux{};
  Tensor<D> contact_stress{};
  Vec<D> boundary_force{};
};

// Sample points binned in cubic cells of half a kernel's cutoff (compressed rows, the points
// in cell order): a contact's segment then visits about half the points that cells of the
// cutoff would give. Shared by the windows that sample the same map.
template <int D>
class SampleGrid {
public:
  SampleGrid(double cutoff, std::vector<SamplePoint<D>> points);
  int layers() const { return cells_[D - 1]; }
  // The layer a height lies in (clamped to the grid's).
  int layer_of(double height) const {
    return std::clamp(static_cast<int>((height - origin_[D - 1]) / cell_), 0, cells_[D - 1] - 1);
  }
  // The points' bounding box.
  const Vec<D>& lower() const { return origin_; }
  const Vec<D>& upper() const { return upper_; }
  // Calls visit(point) for the points in cells touching [lo − cutoff, hi + cutoff] whose layer
  // (cell row in height) lies in [layers.first, layers.second).
  template <class Visit>
  void for_points_near(const Vec<D>& lo, const Vec<D>& hi, std::pair<int, int> layers, Visit&& visit) const;

private:
  double cutoff_, cell_;
  std::vector<SamplePoint<D>> points_;
  Vec<D> origin_{}, upper_{};
  std::array<int, D> cells_{};
  std::vector<std::uint32_t> cell_start_;  // cell c's points: points_[cell_start_[c], cell_start_[c + 1])
};

// Accumulates the fields of snapshots at a grid's sample points, into their pixels.
template <int D>
class CoarseGrainer {
public:
  // `grid` must be binned for this kernel's cutoff. With `fines_species` (a mixture's smallest
  // particles) the density of that species is summed apart too. `periodic`: the container's
  // (Container::periodic); particles may lie anywhere along its axes, within the period or not.
  CoarseGrainer(GaussianKernel<D> kernel, std::shared_ptr<const SampleGrid<D>> grid, std::size_t pixels,
                int fines_species = -1, const Periodicity<D>& periodic = {});
  int fines_species() const { return fines_species_; }

  // Adds one snapshot: every particle, every contact record (pairs and walls). The sums are
  // the same bits on any number of threads.
  void add(const Particles<D>& particles, const std::vector<ContactRecord<D>>& records, int threads = 1);

  std::uint64_t samples() const { return samples_; }
  // Pixel k's sums over all snapshots added (not yet divided by samples()).
  const CgSums<D>& sums(std::size_t k) const { return sums_[k]; }
  // Pixel k's time average.
  CgSums<D> mean(std::size_t k) const;

  template <class Archive>
  void transfer(Archive& archive) {
    archive(samples_);
    std::vector<CgSums<D>> sums = sums_;
    archive(sums);
    if constexpr (Archive::loading) {
      if (sums.size() != sums_.size()) archive.fail("coarse-grained field of a different grid");
      sums_ = std::move(sums);
    }
  }

private:
  // Calls visit(shift) for each shift by whole periods that brings a source spanning [lo, hi]
  // within the cutoff of the grid's points (just the zero shift along an axis that does not wrap).
  template <class Visit>
  void for_images(const Vec<D>& lo, const Vec<D>& hi, Visit&& visit) const;

  GaussianKernel<D> kernel_;
  std::shared_ptr<const SampleGrid<D>> grid_;
  Periodicity<D> periodic_;
  std::vector<CgSums<D>> sums_;
  std::uint64_t samples_ = 0;
  int fines_species_;
};

// The fields at single points (one pixel each, in x, y, z): the probe a test or a script asks.
template <int D>
std::vector<CgSums<D>> coarse_grain_at(const GaussianKernel<D>& kernel, const std::vector<Vec<D>>& points,
                                       const Particles<D>& particles, const std::vector<ContactRecord<D>>& records,
                                       int fines_species = -1, const Periodicity<D>& periodic = {});

}  // namespace hopperdem

#include "hopperdem/measure/coarse_grain.hpp"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

namespace hopperdem {
namespace {

// A vector in a sample point's basis (a rotation about the vertical axis; 2D: unchanged).
template <int D>
Vec<D> rotated(const Vec<D>& v, const SamplePoint<D>& q) {
  if constexpr (D == 2) return v;
  else return {{q.cos * v[0] + q.sin * v[1], -q.sin * v[0] + q.cos * v[1], v[2]}};
}

template <int D>
void add_outer(Tensor<D>& t, const Vec<D>& a, const Vec<D>& b, double weight) {
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) t[i * D + j] += weight * a[i] * b[j];
}

}  // namespace

template <int D>
SampleGrid<D>::SampleGrid(double cutoff, std::vector<SamplePoint<D>> points)
    : cutoff_(cutoff), cell_(0.5 * cutoff) {
  for (int k = 0; k < D; ++k) origin_[k] = upper_[k] = points.empty() ? 0.0 : points[0].position[k];
  for (const auto& q : points)
    for (int k = 0; k < D; ++k) {
      origin_[k] = std::min(origin_[k], q.position[k]);
      upper_[k] = std::max(upper_[k], q.position[k]);
    }
  std::size_t count = 1;
  for (int k = 0; k < D; ++k) {
    cells_[k] = static_cast<int>(std::floor((upper_[k] - origin_[k]) / cell_)) + 1;
    count *= cells_[k];
  }
  auto cell_of = [&](const Vec<D>& x) {
    std::size_t index = 0;
    for (int k = D - 1; k >= 0; --k)
      index = index * cells_[k] + std::clamp(static_cast<int>((x[k] - origin_[k]) / cell_), 0, cells_[k] - 1);
    return index;
  };
  cell_start_.assign(count + 1, 0);
  for (const auto& q : points) ++cell_start_[cell_of(q.position) + 1];
  for (std::size_t c = 0; c < count; ++c) cell_start_[c + 1] += cell_start_[c];
  points_.resize(points.size());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (const auto& q : points) points_[fill[cell_of(q.position)]++] = q;
}

template <int D>
template <class Visit>
void SampleGrid<D>::for_points_near(const Vec<D>& lo, const Vec<D>& hi, std::pair<int, int> layers,
                                    Visit&& visit) const {
  std::array<int, D> first, last;
  for (int k = 0; k < D; ++k) {
    first[k] = std::max(0, static_cast<int>(std::floor((lo[k] - cutoff_ - origin_[k]) / cell_)));
    last[k] = std::min(cells_[k] - 1, static_cast<int>(std::floor((hi[k] + cutoff_ - origin_[k]) / cell_)));
  }
  first[D - 1] = std::max(first[D - 1], layers.first);
  last[D - 1] = std::min(last[D - 1], layers.second - 1);
  for (int k = 0; k < D; ++k)
    if (first[k] > last[k]) return;
  std::array<int, D> c = first;
  while (true) {
    std::size_t index = 0;
    for (int k = D - 1; k >= 0; --k) index = index * cells_[k] + c[k];
    for (std::uint32_t n = cell_start_[index]; n < cell_start_[index + 1]; ++n) visit(points_[n]);
    int k = 0;
    while (k < D && ++c[k] > last[k]) c[k] = first[k], ++k;
    if (k == D) return;
  }
}

template <int D>
CoarseGrainer<D>::CoarseGrainer(GaussianKernel<D> kernel, std::shared_ptr<const SampleGrid<D>> grid, std::size_t pixels,
                                int fines_species, const Periodicity<D>& periodic)
    : kernel_(kernel), grid_(std::move(grid)), periodic_(periodic), sums_(pixels), fines_species_(fines_species) {}

template <int D>
template <class Visit>
void CoarseGrainer<D>::for_images(const Vec<D>& lo, const Vec<D>& hi, Visit&& visit) const {
  // Every image that reaches a point, not only the nearest: the kernel may be wider than half
  // a period, and a particle between rebuilds lies up to a skin beyond the seam.
  std::array<int, D> first{}, last{};
  for (int k = 0; k < D; ++k) {
    if (!periodic_.along[k]) continue;
    const double reach = kernel_.cutoff(), period = periodic_.period[k];
    first[k] = static_cast<int>(std::ceil((grid_->lower()[k] - reach - hi[k]) / period));
    last[k] = static_cast<int>(std::floor((grid_->upper()[k] + reach - lo[k]) / period));
    if (first[k] > last[k]) return;
  }
  std::array<int, D> n = first;
  while (true) {
    Vec<D> shift{};
    for (int k = 0; k < D; ++k) shift[k] = n[k] * periodic_.period[k];
    visit(shift);
    int k = 0;
    while (k < D && ++n[k] > last[k]) n[k] = first[k], ++k;
    if (k == D) return;
  }
}

template <int D>
void CoarseGrainer<D>::add(const Particles<D>& p, const std::vector<ContactRecord<D>>& records, int threads) {
  ++samples_;
  std::unordered_map<ParticleId, std::size_t> index_of;
  index_of.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) index_of.emplace(p.id[i], i);
  // The contacts' particle a and their branch vectors, from the other end (particle b's
  // nearest image, or the wall's contact point) to a.
  std::vector<std::pair<std::size_t, Vec<D>>> branches(records.size(), {SIZE_MAX, Vec<D>{}});
  for (std::size_t n = 0; n < records.size(); ++n) {
    const auto& r = records[n];
    const auto a = index_of.find(r.a);
    if (a == index_of.end()) continue;
    const Vec<D>& xa = p.position[a->second];
    if (r.wall) {
      branches[n] = {a->second, xa - r.point};
    } else if (const auto b = index_of.find(r.b); b != index_of.end()) {
      branches[n] = {a->second, periodic_.nearest(xa - p.position[b->second])};
    }
  }
  // Each thread owns a band of cell layers (heights): a pixel's points share a height, so each
  // pixel is summed by one thread, its terms in the same order for any thread count and any
  // bands. The bands hold about equal numbers of particles and contacts: a bed fills the lower
  // layers of its container only, and equal counts of layers left one thread the work.
  const int layers = grid_->layers();
  threads = std::clamp(threads, 1, layers);
  std::vector<std::size_t> work(layers + 1, 0);  // work[l + 1]: the particles and contacts in layer l
  for (std::size_t i = 0; i < p.size(); ++i) ++work[grid_->layer_of(p.position[i][D - 1]) + 1];
  for (const auto& branch : branches)
    if (branch.first != SIZE_MAX) ++work[grid_->layer_of(p.position[branch.first][D - 1]) + 1];
  for (int l = 0; l < layers; ++l) work[l + 1] += work[l];
  std::vector<int> band_start(threads + 1, layers);
  band_start[0] = 0;
  for (int band = 1; band < threads; ++band) {
    const std::size_t share = work[layers] * band / threads;
    band_start[band] = static_cast<int>(std::upper_bound(work.begin(), work.end(), share) - work.begin()) - 1;
    band_start[band] = std::clamp(band_start[band], band_start[band - 1], layers);
  }
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (int band = 0; band < threads; ++band) {
    const std::pair<int, int> mine{band_start[band], band_start[band + 1]};
    for (std::size_t i = 0; i < p.size(); ++i) {
      const bool fine = p.species[i] == fines_species_;
      for_images(p.position[i], p.position[i], [&](const Vec<D>& shift) {
        const Vec<D> x = p.position[i] + shift;
        grid_->for_points_near(x, x, mine, [&](const SamplePoint<D>& q) {
          const double phi = kernel_.at(norm2(x - q.position));
          if (phi == 0.0) return;
          CgSums<D>& s = sums_[q.pixel];
          const double mass = q.weight * p.mass[i] * phi;
          const Vec<D> v = rotated(p.velocity[i], q);
          s.density += mass;
          if (fine) s.fines_density += mass;
          for (int k = 0; k < D; ++k) s.momentum[k] += mass * v[k];
          add_outer<D>(s.momentum_flux, v, v, mass);
        });
      });
    }
    for (std::size_t n = 0; n < records.size(); ++n) {
      if (branches[n].first == SIZE_MAX) continue;
      const ContactRecord<D>& r = records[n];
      const Vec<D>& branch = branches[n].second;
      const Vec<D>& a = p.position[branches[n].first];
      const Vec<D> other = a - branch;
      Vec<D> lo, hi;
      for (int k = 0; k < D; ++k) lo[k] = std::min(a[k], other[k]), hi[k] = std::max(a[k], other[k]);
      const auto line = kernel_.branch(branch);
      for_images(lo, hi, [&](const Vec<D>& shift) {
        const Vec<D> xa = a + shift, point = r.point + shift;
        grid_->for_points_near(lo + shift, hi + shift, mine, [&](const SamplePoint<D>& q) {
          const double psi = kernel_.along(xa - q.position, line);
          const double phi = r.wall ? kernel_.at(norm2(point - q.position)) : 0.0;
          if (psi == 0.0 && phi == 0.0) return;
          CgSums<D>& s = sums_[q.pixel];
          const Vec<D> f = rotated(r.force_on_a, q);
          add_outer<D>(s.contact_stress, f, rotated(branch, q), q.weight * psi);
          for (int k = 0; k < D; ++k) s.boundary_force[k] += q.weight * phi * f[k];
        });
      });
    }
  }
}

template <int D>
CgSums<D> CoarseGrainer<D>::mean(std::size_t k) const {
  CgSums<D> m = sums_[k];
  if (samples_ == 0) return m;
  const double scale = 1.0 / static_cast<double>(samples_);
  m.density *= scale;
  m.fines_density *= scale;
  for (int k = 0; k < D; ++k) m.momentum[k] *= scale, m.boundary_force[k] *= scale;
  for (auto& x : m.momentum_flux) x *= scale;
  for (auto& x : m.contact_stress) x *= scale;
  return m;
}

template <int D>
std::vector<CgSums<D>> coarse_grain_at(const GaussianKernel<D>& kernel, const std::vector<Vec<D>>& points,
                                       const Particles<D>& particles, const std::vector<ContactRecord<D>>& records,
                                       int fines_species, const Periodicity<D>& periodic) {
  std::vector<SamplePoint<D>> samples;
  for (std::uint32_t k = 0; k < points.size(); ++k) samples.push_back({points[k], k});
  CoarseGrainer<D> grainer(kernel, std::make_shared<const SampleGrid<D>>(kernel.cutoff(), std::move(samples)),
                           points.size(), fines_species, periodic);
  grainer.add(particles, records);
  std::vector<CgSums<D>> out;
  for (std::size_t k = 0; k < points.size(); ++k) out.push_back(grainer.sums(k));
  return out;
}

template class SampleGrid<2>;
template class SampleGrid<3>;
template class CoarseGrainer<2>;
template class CoarseGrainer<3>;
template std::vector<CgSums<2>> coarse_grain_at(const GaussianKernel<2>&, const std::vector<Vec<2>>&,
                                                const Particles<2>&, const std::vector<ContactRecord<2>>&, int,
                                                const Periodicity<2>&);
template std::vector<CgSums<3>> coarse_grain_at(const GaussianKernel<3>&, const std::vector<Vec<3>>&,
                                                const Particles<3>&, const std::vector<ContactRecord<3>>&, int,
                                                const Periodicity<3>&);

}  // namespace hopperdem

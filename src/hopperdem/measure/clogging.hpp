#pragma once
// Clogging statistics (issue 13). Of a run: the avalanche sizes (particles discharged between
// clogs), whose distribution experiments find exponential in its tail (Zuriguel et al. 2005).
// Over runs at several orifices: the mean size against R = B/d, fitted both as a power-law
// divergence at a critical orifice, ⟨s⟩ = A (R_c − R)^−γ (Zuriguel et al. 2005), and as an
// exponential growth with no critical orifice, ⟨s⟩ = A exp(C R^D) (Thomas & Durian 2015). The
// literature argues over which holds, so both come with their R² on ln⟨s⟩.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <vector>

#include "hopperdem/measure/theory.hpp"
#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

// ln P(S ≥ s) against s over the tail (s at or above the median): a line of slope −1/scale.
struct ExponentialTail {
  double from = NAN, scale = NAN, r2 = NAN;
  std::size_t points = 0;  // distinct sizes in the tail
};

struct AvalancheStatistics {
  std::size_t count = 0;
  double mean = NAN, standard_error = NAN, median = NAN;
  ExponentialTail tail;
};

inline AvalancheStatistics avalanche_statistics(std::vector<double> sizes) {
  AvalancheStatistics out;
  out.count = sizes.size();
  if (sizes.empty()) return out;
  std::sort(sizes.begin(), sizes.end());
  const double n = static_cast<double>(sizes.size());
  double sum = 0, sum2 = 0;
  for (const double s : sizes) sum += s, sum2 += s * s;
  out.mean = sum / n;
  if (sizes.size() > 1) out.standard_error = std::sqrt(std::max(sum2 - n * out.mean * out.mean, 0.0) / (n - 1) / n);
  const std::size_t half = sizes.size() / 2;
  out.median = sizes.size() % 2 ? sizes[half] : 0.5 * (sizes[half - 1] + sizes[half]);
  std::vector<double> x, y;  // each distinct size of the tail and ln of the share at or above it
  for (std::size_t i = 0; i < sizes.size(); ++i)
    if (sizes[i] >= out.median && (i == 0 || sizes[i] != sizes[i - 1])) {
      x.push_back(sizes[i]);
      y.push_back(std::log((n - static_cast<double>(i)) / n));
    }
  out.tail.from = out.median;
  out.tail.points = x.size();
  if (x.size() >= 3) {
    const theory::LineFit line = theory::fit_line(x, y);
    if (line.slope < 0) out.tail.scale = -1.0 / line.slope;
    out.tail.r2 = line.r2;
  }
  return out;
}

// R² of a fit's ln⟨s⟩ against the data's, about the data's mean.
inline double log_r2(const std::vector<double>& log_mean, const std::vector<double>& log_fit) {
  double mean = 0;
  for (const double v : log_mean) mean += v / static_cast<double>(log_mean.size());
  double residual = 0, total = 0;
  for (std::size_t k = 0; k < log_mean.size(); ++k) {
    residual += (log_mean[k] - log_fit[k]) * (log_mean[k] - log_fit[k]);
    total += (log_mean[k] - mean) * (log_mean[k] - mean);
  }
  return total > 0 ? 1.0 - residual / total : NAN;
}

// ⟨s⟩ = A (R_c − R)^−γ: for each R_c above the largest R, γ and ln A are a line of ln⟨s⟩
// against ln(R_c − R); R_c is the one of least squares (a scan of offsets from 10⁻³ to 10³,
// then golden-section refinement). Three parameters: three points fit exactly when ln⟨s⟩ is
// convex in R. When it is not, the least squares lie at R_c → ∞ (a divergence ever further
// off, which is the exponential's shape): `diverges` is false and no parameter is given.
struct PowerLawFit {
  bool diverges = false;
  double amplitude = NAN, critical_ratio = NAN, exponent = NAN, r2 = NAN;
  int degrees_of_freedom = 0;
};
inline PowerLawFit fit_power_law_divergence(const std::vector<double>& ratio, const std::vector<double>& mean) {
  PowerLawFit fit;
  if (ratio.size() < 3 || mean.size() != ratio.size() ||
      std::any_of(mean.begin(), mean.end(), [](double m) { return !(m > 0); }))
    return fit;
  std::vector<double> log_mean;
  for (const double m : mean) log_mean.push_back(std::log(m));
  const double top = *std::max_element(ratio.begin(), ratio.end());
  auto line_at = [&](double offset) {  // R_c = top + offset
    std::vector<double> x;
    for (const double r : ratio) x.push_back(std::log(top + offset - r));
    return theory::fit_line(x, log_mean);
  };
  auto residual = [&](double log_offset) {
    const double offset = std::exp(log_offset);
    const theory::LineFit line = line_at(offset);
    double sum = 0;
    for (std::size_t k = 0; k < ratio.size(); ++k) {
      const double e = log_mean[k] - (line.intercept + line.slope * std::log(top + offset - ratio[k]));
      sum += e * e;
    }
    return sum;
  };
  const double lowest = std::log(1e-3), highest = std::log(1e3);
  constexpr int kScan = 600;
  double best = lowest, best_residual = residual(lowest);
  for (int k = 1; k <= kScan; ++k) {
    const double u = lowest + (highest - lowest) * k / kScan;
    if (const double r = residual(u); r < best_residual) best = u, best_residual = r;
  }
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0), cell = (highest - lowest) / kScan;
  fit.degrees_of_freedom = static_cast<int>(ratio.size()) - 3;
  if (best > highest - 0.5 * cell) return fit;  // still falling at the scan's end: no finite R_c
  fit.diverges = true;
  double a = std::max(lowest, best - cell), b = std::min(highest, best + cell);
  for (int k = 0; k < 100; ++k) {
    const double c = b - golden * (b - a), d = a + golden * (b - a);
    if (residual(c) < residual(d)) b = d;
    else a = c;
  }
  const double offset = std::exp(0.5 * (a + b));
  const theory::LineFit line = line_at(offset);
  fit.amplitude = std::exp(line.intercept);
  fit.critical_ratio = top + offset;
  fit.exponent = -line.slope;
  std::vector<double> log_fit;
  for (const double r : ratio) log_fit.push_back(line.intercept + line.slope * std::log(top + offset - r));
  fit.r2 = log_r2(log_mean, log_fit);
  return fit;
}

// ⟨s⟩ = A exp(C R^p): a line of ln⟨s⟩ against R^p (p: the dimension, Thomas & Durian's).
struct ExponentialGrowthFit {
  double amplitude = NAN, rate = NAN, power = NAN, r2 = NAN;
  int degrees_of_freedom = 0;
};
inline ExponentialGrowthFit fit_exponential_growth(const std::vector<double>& ratio, const std::vector<double>& mean,
                                                   double power) {
  ExponentialGrowthFit fit;
  fit.power = power;
  if (ratio.size() < 2 || mean.size() != ratio.size() ||
      std::any_of(mean.begin(), mean.end(), [](double m) { return !(m > 0); }))
    return fit;
  std::vector<double> x, log_mean, log_fit;
  for (std::size_t k = 0; k < ratio.size(); ++k) {
    x.push_back(std::pow(ratio[k], power));
    log_mean.push_back(std::log(mean[k]));
  }
  const theory::LineFit line = theory::fit_line(x, log_mean);
  fit.amplitude = std::exp(line.intercept);
  fit.rate = line.slope;
  for (const double v : x) log_fit.push_back(line.intercept + line.slope * v);
  fit.r2 = log_r2(log_mean, log_fit);
  fit.degrees_of_freedom = static_cast<int>(ratio.size()) - 2;
  return fit;
}

inline nlohmann::ordered_json to_json(const AvalancheStatistics& a) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
  return {{"count", a.count},
          {"mean", number(a.mean)},
          {"standard_error", number(a.standard_error)},
          {"median", number(a.median)},
          {"exponential_tail", {{"from", number(a.tail.from)}, {"scale", number(a.tail.scale)},
                                {"r2", number(a.tail.r2)}, {"points", a.tail.points}}}};
}

// The "clogging" block of summary.json: every clog, and the statistics of the avalanches
// between them. The first avalanche, from t_open, starts from the settled bed rather than from
// a broken arch: it is listed but left out of the statistics, as experiments do.
inline nlohmann::ordered_json clogging_summary(const std::vector<ClogEvent>& clogs, double orifice,
                                               double mean_diameter, int target) {
  std::vector<double> sizes;
  for (std::size_t k = 1; k < clogs.size(); ++k) sizes.push_back(static_cast<double>(clogs[k].avalanche));
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const ClogEvent& c : clogs)
    events.push_back({{"flow_stopped", c.flow_stopped}, {"detected", c.detected}, {"avalanche", c.avalanche},
                      {"moved", c.moved}});
  return {{"clogs", clogs.size()},
          {"target", target},
          {"orifice", orifice},
          {"mean_diameter", mean_diameter},
          {"orifice_ratio", orifice / mean_diameter},
          {"avalanches", to_json(avalanche_statistics(sizes))},
          {"note", "avalanche: particles discharged between the flow's (re)start and its clog; the first, from "
                   "t_open, is left out of the statistics; the tail is ln P(S >= s) against s from the median up"},
          {"events", events}};
}

}  // namespace hopperdem

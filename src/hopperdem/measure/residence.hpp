#pragma once
// Residence time (issue 12): how long each discharged particle stayed, counted from t_open and
// from its insertion, and how close the discharge came to first in, first out.
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <vector>

#include "hopperdem/sim/simulation.hpp"

namespace hopperdem {

// Ranks 1..n of the values, ties given their mean rank.
inline std::vector<double> ranks(const std::vector<double>& values) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  std::vector<double> rank(values.size());
  for (std::size_t start = 0; start < order.size();) {
    std::size_t end = start;
    while (end + 1 < order.size() && values[order[end + 1]] == values[order[start]]) ++end;
    for (std::size_t k = start; k <= end; ++k) rank[order[k]] = 0.5 * (start + end) + 1.0;
    start = end + 1;
  }
  return rank;
}

// Spearman's rank correlation (Pearson's of the ranks); NaN for fewer than two or no spread.
inline double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2 || x.size() != y.size()) return NAN;
  const std::vector<double> a = ranks(x), b = ranks(y);
  const double mean = 0.5 * (x.size() + 1.0);
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ab += (a[k] - mean) * (b[k] - mean);
    aa += (a[k] - mean) * (a[k] - mean);
    bb += (b[k] - mean) * (b[k] - mean);
  }
  return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : NAN;
}

// The "residence" block of summary.json: of the particles discharged, the mean and spread of
// the time from t_open and from insertion to crossing the outlet, and the first-in-first-out
// index, Spearman's correlation of insertion order (the ids) with discharge time (+1: strictly
// first in, first out; about 0 for a funnel that takes the core first).
inline nlohmann::ordered_json residence_summary(const std::vector<DischargeEvent>& events, double open) {
  nlohmann::ordered_json out = {{"discharged", events.size()}};
  if (events.empty()) return out;
  std::vector<double> ids, times;
  double sum_open = 0, sum_open2 = 0, sum_inserted = 0, sum_inserted2 = 0;
  for (const DischargeEvent& e : events) {
    ids.push_back(static_cast<double>(e.id));
    times.push_back(e.time);
    const double from_open = e.time - open, from_insertion = e.time - e.inserted;
    sum_open += from_open, sum_open2 += from_open * from_open;
    sum_inserted += from_insertion, sum_inserted2 += from_insertion * from_insertion;
  }
  const double n = static_cast<double>(events.size());
  auto spread = [n](double sum, double sum2) { return std::sqrt(std::max(sum2 / n - (sum / n) * (sum / n), 0.0)); };
  out["from_open"] = {{"mean", sum_open / n}, {"sd", spread(sum_open, sum_open2)}};
  out["from_insertion"] = {{"mean", sum_inserted / n}, {"sd", spread(sum_inserted, sum_inserted2)}};
  const double fifo = spearman(ids, times);
  out["fifo_index"] = std::isnan(fifo) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(fifo);
  return out;
}

}  // namespace hopperdem

#pragma once
// The paper's figures as `hopperdem reproduce` checks them, read at run time from
// examples/paper/figures.toml (whose head describes its fields): each figure's runs, pictures
// and the rows of its table, or for Fig. 16 a sweep over orifices and hopper angles.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "child_runs.hpp"
#include "sweep.hpp"

namespace hopperdem::app {

inline constexpr const char* kRate = "discharge.mean_rate";  // a run's rate in its summary.json

// A row of a report's table.
struct Check {
  std::string quantity;
  std::optional<double> paper, ours;
  std::string tolerance;     // in words
  std::optional<bool> pass;  // none: reported only
};

Check relative(const std::string& quantity, std::optional<double> paper, std::optional<double> ours, double tolerance);
Check at_least(const std::string& quantity, std::optional<double> ours, double minimum, const std::string& paper_words);
Check reported(const std::string& quantity, std::optional<double> paper, std::optional<double> ours);

// A number of the report, from the runs' summaries; none where what it needs is missing.
using Value = std::function<std::optional<double>(const Summaries&)>;

// A row as figures.toml gives it.
struct CheckRule {
  enum class Verdict { reported, within, at_least, above, below, increasing };
  std::string quantity;
  Value ours, paper;  // paper: empty where the paper gives none
  Verdict verdict = Verdict::reported;
  double within = 0;          // Verdict::within: the relative tolerance
  std::vector<Value> bounds;  // what ours is compared with, or the chain that must increase
  std::string tolerance;      // the words of the other verdicts
};

// A grid of runs of one scenario over hopper.half_angle × hopper.orifice, as `hopperdem sweep`
// would run it.
struct SweepGrid {
  std::string name;  // the runs are NAME/half_angle-A_orifice-B
  std::filesystem::path scenario;
  int dimension = 2;
  std::vector<Variation> vary;
  double beverloo_coefficient = 0;  // the paper's fitted C
};

struct FigureSweep {
  std::vector<Variation> vary;  // of the report's sweep.csv and sweep.json: every grid's values
  std::vector<SweepGrid> grids;
  double rate_within = 0, beverloo_k = 0, r2_at_least = 0;
};

struct Figure {
  std::string id, title;
  std::vector<RunSpec> runs;
  std::vector<std::pair<std::string, std::string>> pictures;  // (run, png)
  std::vector<CheckRule> checks;
  std::optional<FigureSweep> sweep;  // its runs are the grids'
};

// Reads the figures; throws InputError naming the file, the place, the field and what is allowed.
std::vector<Figure> load_figures(const std::filesystem::path& file);

// The rows of the figure's table, from the summaries of its runs.
std::vector<Check> figure_checks(const Figure& figure, const Summaries& s);

}  // namespace hopperdem::app

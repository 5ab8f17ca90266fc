#include "paper_figures.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>

#include "hopperdem/errors.hpp"
#include "hopperdem/measure/theory.hpp"

namespace hopperdem::app {

namespace fs = std::filesystem;

Check relative(const std::string& quantity, std::optional<double> paper, std::optional<double> ours, double tolerance) {
  Check c{quantity, paper, ours, fmt::format("±{:.0f} %", 100 * tolerance), std::nullopt};
  if (paper && ours && *paper != 0) c.pass = std::abs(*ours - *paper) <= tolerance * std::abs(*paper);
  return c;
}
Check at_least(const std::string& quantity, std::optional<double> ours, double minimum,
               const std::string& paper_words) {
  Check c{quantity, std::nullopt, ours, fmt::format("≥ {} ({})", minimum, paper_words), std::nullopt};
  if (ours) c.pass = *ours >= minimum;
  return c;
}
Check reported(const std::string& quantity, std::optional<double> paper, std::optional<double> ours) {
  return {quantity, paper, ours, "reported", std::nullopt};
}

namespace {

using Verdict = CheckRule::Verdict;

constexpr const char* kValueForms =
    "a number, \"RUN:key.path\", { beverloo = \"RUN\" }, { ratio = [A, B] }, { difference = [A, B] } or "
    "{ beverloo_rate = { dimension, coefficient, solid_fraction, orifice, k, mean_diameter } }";

// A table of the file, for messages: "FILE:LINE:COLUMN: figure '6', check 2: ...".
struct Place {
  const fs::path& file;
  std::string what;

  InputError error(const toml::node& node, const std::string& problem) const {
    const auto& at = node.source().begin;
    return InputError(fmt::format("{}:{}:{}: {}: {}", file.string(), at.line, at.column, what, problem));
  }
  [[noreturn]] void fail(const toml::node& node, const std::string& problem) const { throw error(node, problem); }
  Place in(const std::string& part) const { return {file, what + ", " + part}; }
};

void only(const toml::table& table, std::initializer_list<std::string_view> allowed, const Place& at) {
  for (const auto& [key, node] : table)
    if (std::find(allowed.begin(), allowed.end(), key.str()) == allowed.end())
      at.fail(node, fmt::format("unknown field '{}' (allowed: {})", key.str(), fmt::join(allowed, ", ")));
}

const toml::node& field(const toml::table& table, std::string_view key, std::string_view allowed, const Place& at) {
  const toml::node* node = table.get(key);
  if (!node) at.fail(table, fmt::format("'{}' is missing (allowed: {})", key, allowed));
  return *node;
}

std::string text(const toml::table& table, std::string_view key, const Place& at) {
  const toml::node& node = field(table, key, "a string", at);
  if (!node.is_string()) at.fail(node, fmt::format("'{}' must be a string", key));
  return node.as_string()->get();
}

double read_number(const toml::node& node, std::string_view name, const Place& at) {
  if (const auto* integer = node.as_integer()) return static_cast<double>(integer->get());
  if (const auto* real = node.as_floating_point()) return real->get();
  at.fail(node, fmt::format("'{}' must be a number", name));
}

double read_number(const toml::table& table, std::string_view key, const Place& at) {
  return read_number(field(table, key, "a number", at), key, at);
}

std::vector<std::string> strings(const toml::table& table, std::string_view key, const Place& at) {
  const toml::node& node = field(table, key, "an array of strings", at);
  const toml::array* array = node.as_array();
  if (!array || array->empty()) at.fail(node, fmt::format("'{}' must be an array of strings, not empty", key));
  std::vector<std::string> out;
  for (const toml::node& element : *array) {
    if (!element.is_string()) at.fail(element, fmt::format("'{}' must be an array of strings", key));
    out.push_back(element.as_string()->get());
  }
  return out;
}

// The tables of an array of tables ([[key]]), none where it is absent.
std::vector<const toml::table*> tables(const toml::table& table, std::string_view key, const Place& at) {
  std::vector<const toml::table*> out;
  const toml::node* node = table.get(key);
  if (!node) return out;
  const toml::array* array = node->as_array();
  if (!array || !array->is_array_of_tables()) at.fail(*node, fmt::format("'{}' must be tables: [[...{}]]", key, key));
  for (const toml::node& element : *array) out.push_back(element.as_table());
  return out;
}

// NAME.toml beside the figures' file.
fs::path scenario(const toml::node& node, const std::string& name, const fs::path& file, const Place& at) {
  const fs::path path = name + ".toml";
  if (!fs::exists(file.parent_path() / path))
    at.fail(node, fmt::format("no scenario {}", (file.parent_path() / path).string()));
  return path;
}

std::string known_run(const toml::node& node, std::string run, const std::vector<RunSpec>& runs, const Place& at) {
  if (std::none_of(runs.begin(), runs.end(), [&](const RunSpec& r) { return r.name == run; })) {
    std::vector<std::string> names;
    for (const RunSpec& r : runs) names.push_back(r.name);
    at.fail(node, fmt::format("run '{}' is not among the figure's runs ({})", run, fmt::join(names, ", ")));
  }
  return run;
}

Value constant(double v) {
  return [v](const Summaries&) { return std::optional<double>(v); };
}

Value value(const toml::node& node, const std::string& name, const std::vector<RunSpec>& runs, const Place& at) {
  auto wrong = [&](const std::string& why) {
    return at.error(node, fmt::format("{}: {} (allowed: {})", name, why, kValueForms));
  };
  if (node.is_number()) return constant(read_number(node, name, at));
  if (const auto* given = node.as_string()) {
    const std::string& text = given->get();
    const std::size_t colon = text.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
      throw wrong(fmt::format("'{}' is not RUN:key.path", text));
    const std::string run = known_run(node, text.substr(0, colon), runs, at), path = text.substr(colon + 1);
    return [run, path](const Summaries& s) { return number(s, run, path); };
  }
  const toml::table* form = node.as_table();
  if (!form || form->size() != 1) throw wrong("not one of the forms");
  const auto entry = form->begin();  // kept: what it points at lives in the iterator
  const std::string_view kind = entry->first.str();
  const toml::node& inner = entry->second;
  if (kind == "beverloo") {
    if (!inner.is_string()) throw wrong("beverloo names a run");
    const std::string run = known_run(inner, inner.as_string()->get(), runs, at);
    return [run](const Summaries& s) { return beverloo(s, run); };
  }
  if (kind == "ratio" || kind == "difference") {
    const toml::array* pair = inner.as_array();
    if (!pair || pair->size() != 2) throw wrong(fmt::format("{} takes two values, [A, B]", kind));
    const Value a = value(*pair->get(0), fmt::format("{}.{}", name, kind), runs, at);
    const Value b = value(*pair->get(1), fmt::format("{}.{}", name, kind), runs, at);
    if (kind == "ratio")
      return [a, b](const Summaries& s) -> std::optional<double> {
        const auto x = a(s), y = b(s);
        if (x && y && *y != 0) return *x / *y;
        return std::nullopt;
      };
    return [a, b](const Summaries& s) -> std::optional<double> {
      const auto x = a(s), y = b(s);
      if (x && y) return *x - *y;
      return std::nullopt;
    };
  }
  if (kind == "beverloo_rate") {
    const toml::table* p = inner.as_table();
    if (!p) throw wrong("beverloo_rate takes a table");
    const Place in = at.in(name + ".beverloo_rate");
    only(*p, {"dimension", "coefficient", "solid_fraction", "orifice", "k", "mean_diameter"}, in);
    const double dimension = read_number(*p, "dimension", in);
    if (dimension != 2 && dimension != 3) in.fail(*p->get("dimension"), "'dimension' must be 2 or 3");
    const int d = static_cast<int>(dimension);
    const double coefficient = read_number(*p, "coefficient", in), fraction = read_number(*p, "solid_fraction", in);
    const double orifice = read_number(*p, "orifice", in), k = read_number(*p, "k", in);
    const double diameter = read_number(*p, "mean_diameter", in);
    return constant(
        theory::beverloo_rate(d, coefficient, fraction * theory::particle_density(d), orifice, k, diameter));
  }
  throw wrong(fmt::format("unknown form '{}'", kind));
}

CheckRule check_rule(const toml::table& table, const std::vector<RunSpec>& runs, const Place& at) {
  only(table, {"quantity", "ours", "paper", "within", "at_least", "above", "below", "increasing", "because"}, at);
  CheckRule rule;
  rule.quantity = text(table, "quantity", at);
  rule.ours = value(field(table, "ours", kValueForms, at), "ours", runs, at);
  if (const toml::node* paper = table.get("paper")) rule.paper = value(*paper, "paper", runs, at);
  struct Form {
    std::string_view key;
    Verdict verdict;
    std::string_view symbol;  // before a bound that is a number
  };
  constexpr Form kForms[] = {{"within", Verdict::within, ""},
                             {"at_least", Verdict::at_least, "≥"},
                             {"above", Verdict::above, ">"},
                             {"below", Verdict::below, "<"},
                             {"increasing", Verdict::increasing, ""}};
  const toml::node* given = nullptr;
  std::string_view symbol;
  for (const Form& form : kForms)
    if (const toml::node* node = table.get(form.key)) {
      if (given) at.fail(*node, "give one verdict: within, at_least, above, below or increasing");
      given = node;
      rule.verdict = form.verdict;
      symbol = form.symbol;
    }
  const toml::node* because = table.get("because");
  if (rule.verdict == Verdict::reported || rule.verdict == Verdict::within) {
    if (because) at.fail(*because, "'because' goes with at_least, above, below or increasing");
    if (rule.verdict == Verdict::within) {
      if (!rule.paper) at.fail(*given, "'within' compares with 'paper', which is missing");
      rule.within = read_number(*given, "within", at);
    }
    return rule;
  }
  const std::string words = text(table, "because", at);
  const toml::array* list = given->as_array();
  if (rule.verdict == Verdict::increasing && (!list || list->size() < 2))
    at.fail(*given, fmt::format("'increasing' takes two or more values (allowed: {})", kValueForms));
  if (list)
    for (const toml::node& bound : *list) rule.bounds.push_back(value(bound, "a bound", runs, at));
  else
    rule.bounds.push_back(value(*given, "the bound", runs, at));
  rule.tolerance = given->is_number() ? fmt::format("{} {} ({})", symbol, read_number(*given, "", at), words) : words;
  return rule;
}

std::vector<Variation> angles_and_orifices(const toml::table& table, const Place& at) {
  return {{"hopper.half_angle", strings(table, "half_angle", at)}, {"hopper.orifice", strings(table, "orifice", at)}};
}

std::vector<RunSpec> grid_runs(const SweepGrid& grid) {
  return app::grid_runs(grid.name + "/", grid.scenario, grid.vary);
}

FigureSweep figure_sweep(const toml::table& table, const fs::path& file, const Place& at) {
  only(table, {"half_angle", "orifice", "rate_within", "beverloo_k", "r2_at_least", "grid"}, at);
  FigureSweep sweep{angles_and_orifices(table, at),
                    {},
                    read_number(table, "rate_within", at),
                    read_number(table, "beverloo_k", at),
                    read_number(table, "r2_at_least", at)};
  for (const toml::table* grid : tables(table, "grid", at)) {
    const Place in = at.in(fmt::format("grid {}", sweep.grids.size() + 1));
    only(*grid, {"name", "scenario", "dimension", "half_angle", "orifice", "beverloo_coefficient"}, in);
    const double dimension = read_number(*grid, "dimension", in);
    if (dimension != 2 && dimension != 3) in.fail(*grid->get("dimension"), "'dimension' must be 2 or 3");
    sweep.grids.push_back(
        {text(*grid, "name", in), scenario(*grid->get("scenario"), text(*grid, "scenario", in), file, in),
         static_cast<int>(dimension), angles_and_orifices(*grid, in), read_number(*grid, "beverloo_coefficient", in)});
    for (std::size_t k = 0; k < sweep.vary.size(); ++k)
      for (const std::string& v : sweep.grids.back().vary[k].values)
        if (std::find(sweep.vary[k].values.begin(), sweep.vary[k].values.end(), v) == sweep.vary[k].values.end())
          in.fail(*grid, fmt::format("{} {} is not among [figure.sweep]'s ({})", sweep.vary[k].key, v,
                                     fmt::join(sweep.vary[k].values, ", ")));
  }
  if (sweep.grids.empty()) at.fail(table, "no [[figure.sweep.grid]]");
  return sweep;
}

// `number`: the figure's place in the file, which names it until its id is known.
Figure figure(const toml::table& table, const fs::path& file, std::size_t number) {
  const std::string id = text(table, "id", {file, fmt::format("figure {}", number)});
  const Place at{file, fmt::format("figure '{}'", id)};
  only(table, {"id", "title", "runs", "pictures", "check", "sweep"}, at);
  Figure f{id, text(table, "title", at), {}, {}, {}, {}};
  if (const toml::node* sweep = table.get("sweep")) {
    for (std::string_view key : {"runs", "pictures", "check"})
      if (const toml::node* node = table.get(key))
        at.fail(*node, fmt::format("a figure with a sweep takes its runs and rows from it: no '{}'", key));
    if (!sweep->is_table()) at.fail(*sweep, "'sweep' must be a table: [figure.sweep]");
    f.sweep = figure_sweep(*sweep->as_table(), file, at.in("sweep"));
    for (const SweepGrid& grid : f.sweep->grids)
      for (RunSpec& run : grid_runs(grid)) f.runs.push_back(std::move(run));
    return f;
  }
  for (const std::string& run : strings(table, "runs", at))
    f.runs.push_back({run, scenario(*table.get("runs"), run, file, at), {}});
  if (table.get("pictures"))
    for (const std::string& picture : strings(table, "pictures", at)) {
      const std::size_t slash = picture.find('/');
      if (slash == std::string::npos || slash + 1 == picture.size())
        at.fail(*table.get("pictures"), fmt::format("picture '{}' is not RUN/PNG", picture));
      f.pictures.push_back({known_run(table, picture.substr(0, slash), f.runs, at), picture.substr(slash + 1)});
    }
  for (const toml::table* check : tables(table, "check", at))
    f.checks.push_back(check_rule(*check, f.runs, at.in(fmt::format("check {}", f.checks.size() + 1))));
  return f;
}

std::string series_name(int dimension, const std::string& angle) {
  return fmt::format("{}D {}", dimension, angle == "90" ? "FF" : "MF");
}

// Each run's W against Beverloo, then per series of one dimension and angle, Beverloo fitted.
std::vector<Check> sweep_checks(const FigureSweep& sweep, const Summaries& s) {
  std::vector<Check> checks;
  auto setting = [](const std::string& override) { return override.substr(override.find('=') + 1); };
  for (const SweepGrid& grid : sweep.grids)
    for (const RunSpec& run : grid_runs(grid)) {
      const std::string angle = setting(run.overrides[0]), b = setting(run.overrides[1]);
      checks.push_back(
          relative(fmt::format("{} B = {}: W against Beverloo{} (overlap-corrected density)",
                               series_name(grid.dimension, angle), b, angle == "90" ? "" : " × Rose & Tanaka"),
                   beverloo(s, run.name), number(s, run.name, kRate), sweep.rate_within));
    }
  for (const SweepGrid& grid : sweep.grids) {
    std::vector<Job> jobs;
    for (RunSpec& run : grid_runs(grid)) jobs.push_back({std::move(run), {}});
    for (const auto& fit : beverloo_fits(jobs, grid.vary, s)) {
      const std::string series = series_name(grid.dimension, fit["settings"]["hopper.half_angle"].get<std::string>());
      checks.push_back(
          reported(series + ": fitted Beverloo C", grid.beverloo_coefficient, fit["coefficient"].get<double>()));
      checks.push_back(reported(series + ": fitted Beverloo k", sweep.beverloo_k, fit["k"].get<double>()));
      // Beverloo's exponent: W ∝ B^(d − 1/2).
      checks.push_back(at_least(series + fmt::format(": R² of W^(1/{}) against B", grid.dimension - 0.5),
                                fit["r2"].get<double>(), sweep.r2_at_least, "Beverloo's exponent"));
    }
  }
  return checks;
}

Check evaluate(const CheckRule& rule, const Summaries& s) {
  const std::optional<double> paper = rule.paper ? rule.paper(s) : std::nullopt, ours = rule.ours(s);
  if (rule.verdict == Verdict::reported) return reported(rule.quantity, paper, ours);
  if (rule.verdict == Verdict::within) return relative(rule.quantity, paper, ours, rule.within);
  Check c{rule.quantity, paper, ours, rule.tolerance, std::nullopt};
  std::vector<double> bounds;
  for (const Value& bound : rule.bounds) {
    const std::optional<double> v = bound(s);
    if (!v) return c;
    bounds.push_back(*v);
  }
  if (rule.verdict == Verdict::increasing) {
    c.pass = std::adjacent_find(bounds.begin(), bounds.end(), std::greater_equal<>()) == bounds.end();
  } else if (ours) {
    c.pass = std::all_of(bounds.begin(), bounds.end(), [&](double bound) {
      return rule.verdict == Verdict::at_least ? *ours >= bound
             : rule.verdict == Verdict::above  ? *ours > bound
                                               : *ours < bound;
    });
  }
  return c;
}

}  // namespace

std::vector<Figure> load_figures(const fs::path& file) {
  if (!fs::exists(file))
    throw InputError(
        fmt::format("{}: not found; `hopperdem reproduce` reads the paper's figures from it "
                    "(examples/paper/figures.toml of the source tree)",
                    file.string()));
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: not valid TOML: {}", file.string(), e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  const Place top{file, "the figures"};
  only(root, {"figure"}, top);
  std::vector<Figure> figures;
  for (const toml::table* table : tables(root, "figure", top)) {
    Figure f = figure(*table, file, figures.size() + 1);
    const Place at{file, fmt::format("figure '{}'", f.id)};
    if (std::any_of(figures.begin(), figures.end(), [&](const Figure& g) { return g.id == f.id; }))
      at.fail(*table, fmt::format("figure id '{}' is given twice", f.id));
    if (f.sweep && std::any_of(figures.begin(), figures.end(), [](const Figure& g) { return g.sweep.has_value(); }))
      at.fail(*table, "only one figure may have a sweep: its sweep.csv is the report's");
    figures.push_back(std::move(f));
  }
  if (figures.empty()) throw InputError(fmt::format("{}: no [[figure]] tables", file.string()));
  return figures;
}

std::vector<Check> figure_checks(const Figure& figure, const Summaries& s) {
  if (figure.sweep) return sweep_checks(*figure.sweep, s);
  std::vector<Check> checks;
  for (const CheckRule& rule : figure.checks) checks.push_back(evaluate(rule, s));
  return checks;
}

}  // namespace hopperdem::app

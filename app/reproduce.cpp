#include "reproduce.hpp"

#include "child_runs.hpp"
#include "paper_figures.hpp"
#include "sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/base64.hpp"
#include "hopperdem/session/run.hpp"

namespace hopperdem::app {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

fs::path project_directory(const fs::path& self) {
  for (fs::path dir = fs::absolute(self).parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path())
    if (fs::exists(dir / "examples" / "paper") && fs::exists(dir / "scripts" / "plot_run.py")) return dir;
  return HOPPERDEM_SOURCE_DIR;
}

bool run_plot_script(const fs::path& project, const std::string& script, const fs::path& directory,
                     std::string* message) {
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string command = fmt::format("'{}' '{}' '{}' > '{}' 2>&1", python, (project / "scripts" / script).string(),
                                          directory.string(), (directory / "plot.log").string());
  const int status = std::system(command.c_str());
  if (status != 0 && message)
    *message = fmt::format("plotting failed (see {}); needs {} with matplotlib (Debian: python3-matplotlib)",
                           (directory / "plot.log").string(), python);
  return status == 0;
}

bool plot_run(const fs::path& project, const fs::path& run_directory, std::string* message) {
  return run_plot_script(project, "plot_run.py", run_directory, message);
}

namespace {

// ------------------------------------------------------------------ the conventions study
struct Variant {
  std::string name, what;
  std::vector<std::string> overrides_2d, overrides_3d;
};

std::vector<Variant> convention_variants() {
  return {{"baseline", "SPEC's conventions", {}, {}},
          {"damping-absolute", "absolute dashpots c_n = c_t = 0.5", {"contact.damping_model=absolute"},
           {"contact.damping_model=absolute"}},
          {"wall-plane", "sphere/disc-plane wall contact", {"contact.wall_model=plane"}, {"contact.wall_model=plane"}},
          {"lever-radius", "lever arm = radius", {"contact.lever_arm=radius"}, {"contact.lever_arm=radius"}},
          {"cap-elastic", "Coulomb cap on the elastic part", {"contact.coulomb_cap=elastic"},
           {"contact.coulomb_cap=elastic"}},
          {"fill-slow", "filling at half the rate (later t_open)",
           {"fill.rate=10", "time.open=120", "time.stop=150"},
           {"fill.rate=100", "time.open=50", "time.stop=65"}},
          {"fill-top", "insertion slab fixed at the hopper top (half the step: faster impacts)",
           {"fill.slab=top", "time.step=0.0005"}, {"fill.slab=top", "time.step=0.0005"}},
          {"step-halved", "control: time step halved", {"time.step=0.0005"}, {"time.step=0.0005"}},
          {"seed-2", "control: another random seed (statistical scatter)", {"simulation.seed=2"},
           {"simulation.seed=2"}}};
}

// ------------------------------------------------------------------ the report
std::string show(std::optional<double> v) {
  if (!v || std::isnan(*v)) return "–";
  return fmt::format("{:.4g}", *v);
}
std::string verdict(std::optional<bool> pass) { return !pass ? "reported" : *pass ? "pass" : "**miss**"; }

struct Section {
  std::string id, title;
  std::vector<std::pair<std::string, std::string>> pictures;  // (relative path, caption)
  std::vector<Check> checks;
};

std::string image_data_uri(const fs::path& png) {
  std::ifstream in(png, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return "data:image/png;base64," + io::base64_encode(bytes.str());
}

void write_report(const fs::path& out, const std::string& heading, const std::string& preamble,
                  const std::vector<Section>& sections) {
  std::string md = fmt::format("# {}\n\n{}\n\n", heading, preamble);
  std::string html = fmt::format(
      "<!doctype html><html><head><meta charset='utf-8'><title>{0}</title><style>body{{font-family:sans-serif;"
      "max-width:1100px;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px}}"
      ".pass{{color:#060}}.miss{{color:#b00;font-weight:bold}}img{{max-width:48%;margin:4px}}</style></head><body>"
      "<h1>{0}</h1><p>{1}</p>",
      heading, preamble);
  json records = json::array();
  std::size_t passes = 0, misses = 0;
  for (const auto& section : sections) {
    md += fmt::format("## Fig. {}: {}\n\n", section.id, section.title);
    html += fmt::format("<h2>Fig. {}: {}</h2>", section.id, section.title);
    for (const auto& [path, caption] : section.pictures) {
      if (!fs::exists(out / path)) continue;
      md += fmt::format("![{}]({})\n", caption, path);
      html += fmt::format("<img src='{}' alt='{}' title='{}'>", image_data_uri(out / path), caption, caption);
    }
    md += "\n| quantity | paper | ours | tolerance | verdict |\n|---|---|---|---|---|\n";
    html += "<table><tr><th>quantity</th><th>paper</th><th>ours</th><th>tolerance</th><th>verdict</th></tr>";
    for (const auto& c : section.checks) {
      md += fmt::format("| {} | {} | {} | {} | {} |\n", c.quantity, show(c.paper), show(c.ours), c.tolerance,
                        verdict(c.pass));
      html += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class='{}'>{}</td></tr>", c.quantity,
                          show(c.paper), show(c.ours), c.tolerance, !c.pass ? "" : *c.pass ? "pass" : "miss",
                          !c.pass ? "reported" : *c.pass ? "pass" : "miss");
      passes += c.pass && *c.pass;
      misses += c.pass && !*c.pass;
      records.push_back({{"figure", section.id},
                         {"quantity", c.quantity},
                         {"paper", c.paper && !std::isnan(*c.paper) ? json(*c.paper) : json(nullptr)},
                         {"ours", c.ours && !std::isnan(*c.ours) ? json(*c.ours) : json(nullptr)},
                         {"tolerance", c.tolerance},
                         {"pass", c.pass ? json(*c.pass) : json(nullptr)}});
    }
    md += "\n";
    html += "</table>";
  }
  const std::string tally = fmt::format("{} passed, {} missed, the rest reported.", passes, misses);
  md += tally + "\n";
  html += "<p>" + tally + "</p></body></html>\n";
  io::write_file_atomically(out / "report.md", md);
  io::write_file_atomically(out / "report.html", html);
  io::write_file_atomically(out / "report.json", records.dump(2) + "\n");
  std::cout << fmt::format("report: {} ({}), {}, {}\n{}\n", (out / "report.md").string(), "pictures and tables",
                           (out / "report.html").string(), (out / "report.json").string(), tally);
}

std::string provenance(const fs::path& project) {
  std::string commit = "unknown";
  const std::string command = fmt::format("git -C '{}' rev-parse --short HEAD 2>/dev/null", project.string());
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[64] = {};
    if (fgets(buffer, sizeof buffer, pipe)) commit = std::string(buffer, strcspn(buffer, "\n"));
    pclose(pipe);
  }
  return fmt::format("hopperdem {} ({} build), commit {}", HOPPERDEM_VERSION, HOPPERDEM_BUILD_TYPE, commit);
}

int reproduce_figures(const ReproduceOptions& options, const fs::path& self, const fs::path& project) {
  const fs::path scenarios = project / "examples" / "paper";
  const std::vector<Figure> figures = load_figures(scenarios / "figures.toml");
  std::vector<Figure> chosen;
  const auto& asked = options.figures;
  std::copy_if(figures.begin(), figures.end(), std::back_inserter(chosen), [&](const Figure& f) {
    return asked.empty() || std::find(asked.begin(), asked.end(), f.id) != asked.end();
  });
  if (chosen.empty()) {
    std::string ids;
    for (const auto& f : figures) ids += " " + f.id;
    std::cerr << "error: no such figure; choose from" << ids << "\n";
    return 1;
  }
  std::vector<Job> jobs;
  for (const auto& f : chosen)
    for (const auto& r : f.runs)
      if (std::none_of(jobs.begin(), jobs.end(), [&](const Job& j) { return j.spec.name == r.name; }))
        jobs.push_back({r, options.output_directory / "runs" / r.name});
  std::cout << fmt::format("reproduce: {} figures, {} runs, {} at a time (the 3D runs take several minutes each)\n",
                           chosen.size(), jobs.size(), options.jobs);
  run_all(jobs, options.children(), self, scenarios);
  const Summaries summaries = load_summaries(jobs);
  for (const auto& f : chosen)
    if (f.sweep) {
      std::vector<Job> sweep_jobs;
      for (const RunSpec& run : f.runs) sweep_jobs.push_back({run, options.output_directory / "runs" / run.name});
      write_sweep(options.output_directory, project, sweep_jobs, f.sweep->vary, summaries);
    }
  std::vector<Section> sections;
  for (const auto& f : chosen) {
    Section section{f.id, f.title, {}, figure_checks(f, summaries)};
    if (f.sweep) section.pictures.push_back({"sweep_orifice.png", "discharge rate against orifice size"});
    for (const auto& [run, png] : f.pictures)
      section.pictures.push_back({"runs/" + run + "/plots/" + png, run + ": " + png});
    sections.push_back(std::move(section));
  }
  write_report(options.output_directory,
               "hopperdem: the paper's figures reproduced",
               fmt::format("Langston, Tüzün & Heyes (1995), Chem. Eng. Sci. 50(6) 967–987. Made by `hopperdem "
                           "reproduce` with {}. Each run's folder is under runs/ with its resolved settings.",
                           provenance(project)),
               sections);
  return summaries.size() == jobs.size() ? 0 : 3;
}

int reproduce_conventions(const ReproduceOptions& options, const fs::path& self, const fs::path& project) {
  std::vector<Job> jobs;
  for (const auto& v : convention_variants()) {
    jobs.push_back({{"2d-" + v.name, "fig16-2d-sweep.toml", v.overrides_2d}, options.output_directory / "runs" / ("2d-" + v.name)});
    jobs.push_back({{"3d-" + v.name, "fig16-3d-sweep.toml", v.overrides_3d}, options.output_directory / "runs" / ("3d-" + v.name)});
  }
  std::cout << fmt::format("conventions study: {} runs, {} at a time\n", jobs.size(), options.jobs);
  run_all(jobs, options.children(), self, project / "examples" / "paper");
  const Summaries s = load_summaries(jobs);
  std::vector<Section> sections;
  for (int dimension : {2, 3}) {
    Section section{fmt::format("{}D", dimension), fmt::format("{}D funnel flow: conventions", dimension), {}, {}};
    const double paper_rate = dimension == 2 ? 28 : 90, paper_fraction = dimension == 2 ? 0.83 : 0.53;
    for (const auto& v : convention_variants()) {
      const std::string run = fmt::format("{}d-{}", dimension, v.name);
      section.checks.push_back(reported(v.name + " (" + v.what + "): W", paper_rate, number(s, run, kRate)));
      section.checks.push_back(
          reported(v.name + ": bulk solid fraction", std::nullopt, number(s, run, "measurement.bulk_solid_fraction")));
      section.checks.push_back(reported(v.name + ": solid fraction, overlap-corrected (region)", paper_fraction,
                                        number(s, run, "measurement.packing.overlap_corrected")));
      section.checks.push_back(reported(v.name + ": mean static wall stress", std::nullopt,
                                        number(s, run, "wall_stress.static.mean_normal_stress")));
    }
    // The rate window: the baseline's own discharge record read over another window.
    const std::string base = fmt::format("{}d-baseline", dimension);
    std::ifstream in(options.output_directory / "runs" / base / "discharge.csv");
    std::vector<double> times, masses;
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::stringstream fields(line);
      std::string id, t, m;
      std::getline(fields, id, ',');
      std::getline(fields, t, ',');
      std::getline(fields, m, ',');
      times.push_back(std::stod(t));
      masses.push_back(std::stod(m));
    }
    if (auto open = number(s, base, "phases.open"); open && !times.empty()) {
      const double mass = number(s, base, "discharge.mass_inside_at_open").value_or(0);
      const DischargeRate late = mean_discharge_rate(times, masses, *open, 5.0, 0.5, mass);
      section.checks.push_back(reported("rate window t_open + 5 until half has left (baseline run)", paper_rate,
                                        late.valid ? std::optional<double>(late.rate) : std::nullopt));
    }
    section.pictures.push_back({"runs/" + base + "/plots/discharge.png", base + ": discharge"});
    sections.push_back(std::move(section));
  }
  write_report(options.output_directory, "hopperdem: sensitivity of the results to SPEC's conventions",
               fmt::format("Reduced-size funnel-flow cases (examples/paper/fig16-*-sweep.toml at the paper's B: 2D "
                           "1000 discs, B = 10; 3D 4000 spheres, B = 9), one convention changed per run. Made by "
                           "`hopperdem reproduce --study conventions` with {}.",
                           provenance(project)),
               sections);
  return s.size() == jobs.size() ? 0 : 3;
}

}  // namespace

int reproduce(const ReproduceOptions& options, const fs::path& self) {
  const fs::path project = project_directory(self);
  fs::create_directories(options.output_directory);
  if (options.study == "conventions") return reproduce_conventions(options, self, project);
  if (!options.study.empty()) {
    std::cerr << "error: --study: unknown study '" << options.study << "' (allowed: conventions)\n";
    return 1;
  }
  return reproduce_figures(options, self, project);
}

}  // namespace hopperdem::app

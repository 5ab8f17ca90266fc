#include "reproduce.hpp"

#include "child_runs.hpp"
#include "sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/io/base64.hpp"
#include "hopperdem/measure/theory.hpp"
#include "hopperdem/parallel/threads.hpp"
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

// ------------------------------------------------------------------ the runs
struct Check {
  std::string quantity;
  std::optional<double> paper, ours;
  std::string tolerance;    // in words
  std::optional<bool> pass; // none: reported only
};

Check relative(const std::string& quantity, std::optional<double> paper, std::optional<double> ours, double tolerance) {
  Check c{quantity, paper, ours, fmt::format("±{:.0f} %", 100 * tolerance), std::nullopt};
  if (paper && ours && *paper != 0) c.pass = std::abs(*ours - *paper) <= tolerance * std::abs(*paper);
  return c;
}
Check at_least(const std::string& quantity, std::optional<double> ours, double minimum, const std::string& paper_words) {
  Check c{quantity, std::nullopt, ours, fmt::format("≥ {} ({})", minimum, paper_words), std::nullopt};
  if (ours) c.pass = *ours >= minimum;
  return c;
}
Check reported(const std::string& quantity, std::optional<double> paper, std::optional<double> ours) {
  return {quantity, paper, ours, "reported", std::nullopt};
}
std::optional<double> ratio(std::optional<double> a, std::optional<double> b) {
  if (a && b && *b != 0) return *a / *b;
  return std::nullopt;
}

struct Figure {
  std::string id, title;
  std::vector<RunSpec> runs;
  std::vector<std::pair<std::string, std::string>> pictures;  // (run, png)
  std::function<std::vector<Check>(const Summaries&)> checks;
};

const char* kRate = "discharge.mean_rate";

// Fig. 16: B swept at both hopper angles, in 2D and in 3D, as `hopperdem sweep` would.
const std::vector<Variation>& sweep_variations(int dimension) {
  static const std::vector<Variation> two{{"hopper.half_angle", {"90", "19"}}, {"hopper.orifice", {"4", "6", "8", "10", "12"}}};
  static const std::vector<Variation> three{{"hopper.half_angle", {"90", "19"}}, {"hopper.orifice", {"5", "7", "9", "11"}}};
  return dimension == 2 ? two : three;
}

std::vector<RunSpec> sweep_runs() {
  std::vector<RunSpec> runs;
  for (int dimension : {2, 3})
    for (RunSpec& run : grid_runs(fmt::format("fig16-{}d/", dimension), fmt::format("fig16-{}d-sweep.toml", dimension),
                                  sweep_variations(dimension)))
      runs.push_back(std::move(run));
  return runs;
}

std::vector<Job> sweep_jobs(const fs::path& out) {
  std::vector<Job> jobs;
  for (const RunSpec& run : sweep_runs()) jobs.push_back({run, out / "runs" / run.name});
  return jobs;
}

std::vector<Check> sweep_checks(const Summaries& s) {
  std::vector<Check> checks;
  auto series_name = [](int dimension, const std::string& angle) {
    return fmt::format("{}D {}", dimension, angle == "90" ? "FF" : "MF");
  };
  for (const RunSpec& run : sweep_runs()) {
    const std::string angle = run.overrides[0].substr(run.overrides[0].find('=') + 1);
    const std::string b = run.overrides[1].substr(run.overrides[1].find('=') + 1);
    const int dimension = run.name.rfind("fig16-2d", 0) == 0 ? 2 : 3;
    checks.push_back(relative(fmt::format("{} B = {}: W against Beverloo{} (overlap-corrected density)",
                                          series_name(dimension, angle), b, angle == "90" ? "" : " × Rose & Tanaka"),
                              beverloo(s, run.name), number(s, run.name, kRate), 0.2));
  }
  for (int dimension : {2, 3}) {
    std::vector<Job> jobs;
    for (const RunSpec& run : sweep_runs())
      if (run.name.rfind(fmt::format("fig16-{}d", dimension), 0) == 0) jobs.push_back({run, {}});
    for (const auto& fit : beverloo_fits(jobs, sweep_variations(dimension), s)) {
      const std::string series = series_name(dimension, fit["settings"]["hopper.half_angle"].get<std::string>());
      checks.push_back(reported(series + ": fitted Beverloo C", dimension == 3 ? 0.58 : 1.03, fit["coefficient"].get<double>()));
      checks.push_back(reported(series + ": fitted Beverloo k", 1.4, fit["k"].get<double>()));
      checks.push_back(at_least(series + fmt::format(": R² of W^(1/{}) against B", dimension == 3 ? 2.5 : 1.5),
                                fit["r2"].get<double>(), 0.98, "Beverloo's exponent"));
    }
  }
  return checks;
}

std::vector<Figure> figures() {
  auto runs = [](std::initializer_list<const char*> names) {
    std::vector<RunSpec> out;
    for (const char* n : names) out.push_back({n, std::string(n) + ".toml", {}});
    return out;
  };
  return {
      {"3", "Packing in the lower part of a 2D hopper: monosized and polydisperse",
       runs({"fig03-2d-mono", "fig03-2d-poly"}),
       {{"fig03-2d-mono", "cross_sections.png"}, {"fig03-2d-poly", "cross_sections.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{reported("solid fraction, monosized (nominal)", std::nullopt,
                                            number(s, "fig03-2d-mono", "measurement.packing.nominal")),
                                   reported("solid fraction, polydisperse (nominal)", std::nullopt,
                                            number(s, "fig03-2d-poly", "measurement.packing.nominal"))};
       }},
      {"4", "Filling en masse against gradual filling (monosized discs)",
       runs({"fig04-2d-en-masse", "fig03-2d-mono"}),
       {{"fig04-2d-en-masse", "cross_sections.png"}, {"fig03-2d-mono", "cross_sections.png"}},
       [](const Summaries& s) {
         const char* share = "wall_stress.static.between_active_and_passive_fraction";
         const char* hydrostatic = "wall_stress.static.hydrostatic_ratio";
         const auto gradual = number(s, "fig03-2d-mono", share), en_masse = number(s, "fig04-2d-en-masse", share);
         Check developed{"static wall stress between A and P: gradual share ≥ en masse share", std::nullopt,
                         gradual, "gradual filling gives more fully developed (Janssen-like) wall stresses",
                         std::nullopt};
         if (gradual && en_masse) developed.pass = *gradual >= *en_masse;
         return std::vector<Check>{developed, reported("share between A and P, en masse", std::nullopt, en_masse),
                                   reported("static wall stress / hydrostatic, gradual", std::nullopt,
                                            number(s, "fig03-2d-mono", hydrostatic)),
                                   reported("static wall stress / hydrostatic, en masse", std::nullopt,
                                            number(s, "fig04-2d-en-masse", hydrostatic))};
       }},
      {"5", "The static bed near the base for n = 36, 72, 144 (monosized)",
       runs({"fig03-2d-mono", "fig05-2d-n72", "fig05-2d-n144"}),
       {{"fig03-2d-mono", "cross_sections.png"}, {"fig05-2d-n72", "cross_sections.png"},
        {"fig05-2d-n144", "cross_sections.png"}},
       [](const Summaries& s) {
         const auto h36 = number(s, "fig03-2d-mono", "measurement.free_surface_height");
         const auto h72 = number(s, "fig05-2d-n72", "measurement.free_surface_height");
         const auto h144 = number(s, "fig05-2d-n144", "measurement.free_surface_height");
         Check grows{"bed height grows with n (36 < 72 < 144)", std::nullopt, h144 && h36 ? *h144 - *h36 : NAN,
                     "monotone (paper: less overlap, taller bed)", std::nullopt};
         if (h36 && h72 && h144) grows.pass = *h36 < *h72 && *h72 < *h144;
         return std::vector<Check>{reported("bed height, n = 36", std::nullopt, h36),
                                   reported("bed height, n = 72", std::nullopt, h72),
                                   reported("bed height, n = 144", std::nullopt, h144), grows};
       }},
      {"6", "2D funnel-flow hopper, CI n = 36 (and delta_R = 0.073)", runs({"fig06-2d-ff", "fig06-2d-low-delta-r"}),
       {{"fig06-2d-ff", "wall_stress_static.png"}, {"fig06-2d-ff", "wall_stress_dynamic.png"},
        {"fig06-2d-ff", "discharge.png"}, {"fig06-2d-ff", "cross_sections.png"}},
       [](const Summaries& s) {
         const auto w = number(s, "fig06-2d-ff", kRate);
         return std::vector<Check>{
             relative("discharge rate W", 28, w, 0.15),
             relative("W against Beverloo (overlap-corrected measured density, C = 1.03)", beverloo(s, "fig06-2d-ff"), w,
                      0.15),
             at_least("static wall stress between A and P (share of the vertical wall)",
                      number(s, "fig06-2d-ff", "wall_stress.static.between_active_and_passive_fraction"), 0.5,
                      "most of the vertical section"),
             at_least("static wall friction acting downward (share)",
                      number(s, "fig06-2d-ff", "wall_stress.static.friction_downward_fraction"), 0.8,
                      "all along the wall"),
             reported("F_NM static", 123, number(s, "fig06-2d-ff", "wall_stress.static.max_normal_contact_force")),
             reported("F_NM dynamic", 213, number(s, "fig06-2d-ff", "wall_stress.dynamic.max_normal_contact_force")),
             relative("bulk solid fraction, overlap-corrected (region)", 0.83,
                      number(s, "fig06-2d-ff", "measurement.packing.overlap_corrected"), 0.05),
             relative("W with delta_R = 0.073 / W with 0.73", 1.0,
                      ratio(number(s, "fig06-2d-low-delta-r", kRate), w), 0.05)};
       }},
      {"7", "2D mass-flow hopper, alpha = 19°", runs({"fig07-2d-mf", "fig06-2d-ff"}),
       {{"fig07-2d-mf", "wall_stress_static.png"}, {"fig07-2d-mf", "wall_stress_dynamic.png"},
        {"fig07-2d-mf", "discharge.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{
             relative("discharge rate W", 40, number(s, "fig07-2d-mf", kRate), 0.15),
             relative("W(MF) / W(FF) against Rose & Tanaka", number(s, "fig07-2d-mf", "theory.rose_tanaka_factor"),
                      ratio(number(s, "fig07-2d-mf", kRate), number(s, "fig06-2d-ff", kRate)), 0.15)};
       }},
      {"9", "2D funnel-flow hopper with n = 144", runs({"fig09-2d-n144", "fig06-2d-ff"}),
       {{"fig09-2d-n144", "wall_stress_static.png"}, {"fig09-2d-n144", "discharge.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{relative("W(n = 144) / W(n = 36)", 1.0,
                                            ratio(number(s, "fig09-2d-n144", kRate), number(s, "fig06-2d-ff", kRate)),
                                            0.05)};
       }},
      {"10", "Tall 2D bin: rupture zones and wall-stress peaks (CI 1.2σ, CI force cut-off, Hertz)",
       runs({"fig10-2d-tall-ci", "fig10-2d-tall-ci-force-cutoff", "fig10-2d-tall-hertz"}),
       {{"fig10-2d-tall-ci", "displacement_vectors.png"}, {"fig10-2d-tall-ci", "wall_stress_dynamic.png"},
        {"fig10-2d-tall-ci-force-cutoff", "displacement_vectors.png"},
        {"fig10-2d-tall-ci-force-cutoff", "wall_stress_dynamic.png"},
        {"fig10-2d-tall-hertz", "displacement_vectors.png"}, {"fig10-2d-tall-hertz", "wall_stress_dynamic.png"}},
       [](const Summaries& s) {
         const auto ci = number(s, "fig10-2d-tall-ci", "wall_stress.dynamic.roughness");
         const auto cut = number(s, "fig10-2d-tall-ci-force-cutoff", "wall_stress.dynamic.roughness");
         const auto hertz = number(s, "fig10-2d-tall-hertz", "wall_stress.dynamic.roughness");
         Check peaks{"CI 1.2σ roughest (peaks), force cut-off and Hertz smoother", std::nullopt, ci,
                     "roughness(CI) > both others", std::nullopt};
         if (ci && cut && hertz) peaks.pass = *ci > *cut && *ci > *hertz;
         return std::vector<Check>{reported("wall-stress roughness, CI σ_c = 1.2σ", std::nullopt, ci),
                                   reported("wall-stress roughness, CI force cut-off", std::nullopt, cut),
                                   reported("wall-stress roughness, Hertz", std::nullopt, hertz), peaks};
       }},
      {"11", "Internal normal contact forces per slice (2D FF, CI n = 36)", runs({"fig06-2d-ff"}),
       {{"fig06-2d-ff", "slice_load.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{
             reported("F_NM static", 123, number(s, "fig06-2d-ff", "wall_stress.static.max_normal_contact_force")),
             reported("mean normal load in the region", std::nullopt,
                      number(s, "fig06-2d-ff", "measurement.packing.mean_normal_load"))};
       }},
      {"12", "Zero friction: hydrostatic wall stress (3D and 2D)",
       runs({"fig12-3d-frictionless", "fig12-2d-frictionless"}),
       {{"fig12-3d-frictionless", "wall_stress_static.png"}, {"fig12-3d-frictionless", "wall_stress_dynamic.png"},
        {"fig12-2d-frictionless", "wall_stress_static.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{
             relative("3D static wall stress / hydrostatic (vertical section)", 1.0,
                      number(s, "fig12-3d-frictionless", "wall_stress.static.hydrostatic_ratio"), 0.10),
             relative("2D static wall stress / hydrostatic (vertical section)", 1.0,
                      number(s, "fig12-2d-frictionless", "wall_stress.static.hydrostatic_ratio"), 0.10),
             relative("3D discharge rate W (hydrostatic prediction 400)", 210,
                      number(s, "fig12-3d-frictionless", kRate), 0.15),
             relative("2D discharge rate W (hydrostatic prediction 100)", 60,
                      number(s, "fig12-2d-frictionless", kRate), 0.15)};
       }},
      {"13", "3D funnel-flow hopper, CI n = 36", runs({"fig13-3d-ff"}),
       {{"fig13-3d-ff", "wall_stress_static.png"}, {"fig13-3d-ff", "wall_stress_dynamic.png"},
        {"fig13-3d-ff", "discharge.png"}, {"fig13-3d-ff", "cross_sections.png"}},
       [](const Summaries& s) {
         const auto w = number(s, "fig13-3d-ff", kRate);
         return std::vector<Check>{
             relative("discharge rate W", 90, w, 0.10),
             relative("W against Beverloo with the measured (overlap-corrected) density", beverloo(s, "fig13-3d-ff"), w,
                      0.10),
             reported("Beverloo with the paper's solid fraction 0.53", 94,
                      theory::beverloo_rate(3, 0.58, 0.53 * theory::particle_density(3), 9, 1.4, 0.95)),
             at_least("static wall stress between A and P (share of the vertical wall)",
                      number(s, "fig13-3d-ff", "wall_stress.static.between_active_and_passive_fraction"), 0.5,
                      "most of the vertical section"),
             at_least("static wall friction acting downward (share)",
                      number(s, "fig13-3d-ff", "wall_stress.static.friction_downward_fraction"), 0.8,
                      "all along the wall"),
             reported("solid fraction near the base (nominal)", 0.53,
                      number(s, "fig13-3d-ff", "measurement.packing.nominal")),
             reported("solid fraction (overlap-corrected)", 0.53,
                      number(s, "fig13-3d-ff", "measurement.packing.overlap_corrected"))};
       }},
      {"14", "3D mass-flow hopper, alpha = 19°", runs({"fig14-3d-mf", "fig13-3d-ff"}),
       {{"fig14-3d-mf", "wall_stress_static.png"}, {"fig14-3d-mf", "wall_stress_dynamic.png"},
        {"fig14-3d-mf", "discharge.png"}},
       [](const Summaries& s) {
         return std::vector<Check>{
             relative("discharge rate W", 137, number(s, "fig14-3d-mf", kRate), 0.15),
             relative("W(MF) / W(FF) against Rose & Tanaka", number(s, "fig14-3d-mf", "theory.rose_tanaka_factor"),
                      ratio(number(s, "fig14-3d-mf", kRate), number(s, "fig13-3d-ff", kRate)), 0.15)};
       }},
      {"15", "Tangential engagement δ_t/δ_max, static and discharging (3D, CI and Hertz)",
       runs({"fig13-3d-ff", "fig15-3d-hertz"}),
       {{"fig13-3d-ff", "dt_histogram.png"}, {"fig15-3d-hertz", "dt_histogram.png"}},
       [](const Summaries& s) {
         std::vector<Check> checks;
         for (const char* run : {"fig13-3d-ff", "fig15-3d-hertz"}) {
           const std::string law = std::string(run) == "fig13-3d-ff" ? "CI" : "Hertz";
           const auto flowing = number(s, run, "measurement.tangential_engagement.discharge.sliding_fraction");
           checks.push_back(reported(law + ": share at gross sliding, static", std::nullopt,
                                     number(s, run, "measurement.tangential_engagement.static.sliding_fraction")));
           Check c{law + ": share at gross sliding, discharging", std::nullopt, flowing,
                   "< 0.5 (only a proportion slide)", std::nullopt};
           if (flowing) c.pass = *flowing < 0.5;
           checks.push_back(c);
         }
         return checks;
       }},
      {"16", "Discharge rate against orifice size, 2D and 3D, FF and MF", sweep_runs(), {}, sweep_checks},
  };
}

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
  std::vector<Figure> chosen;
  for (auto& f : figures())
    if (options.figures.empty() || std::find(options.figures.begin(), options.figures.end(), f.id) != options.figures.end())
      chosen.push_back(std::move(f));
  if (chosen.empty()) {
    std::cerr << "error: no such figure; choose from 3 4 5 6 7 9 10 11 12 13 14 15 16\n";
    return 1;
  }
  std::vector<Job> jobs;
  for (const auto& f : chosen)
    for (const auto& r : f.runs)
      if (std::none_of(jobs.begin(), jobs.end(), [&](const Job& j) { return j.spec.name == r.name; }))
        jobs.push_back({r, options.output_directory / "runs" / r.name});
  std::cout << fmt::format("reproduce: {} figures, {} runs, {} at a time (the 3D runs take several minutes each)\n",
                           chosen.size(), jobs.size(), options.jobs);
  run_all(jobs, options.children(), self, project / "examples" / "paper");
  const Summaries summaries = load_summaries(jobs);
  if (std::any_of(chosen.begin(), chosen.end(), [](const Figure& f) { return f.id == "16"; }))
    write_sweep(options.output_directory, project, sweep_jobs(options.output_directory),
                {sweep_variations(2)[0], {"hopper.orifice", {"4", "5", "6", "7", "8", "9", "10", "11", "12"}}}, summaries);
  std::vector<Section> sections;
  for (const auto& f : chosen) {
    Section section{f.id, f.title, {}, f.checks(summaries)};
    if (f.id == "16") section.pictures.push_back({"sweep_orifice.png", "discharge rate against orifice size"});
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

#include "clogging_study.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iostream>

#include "hopperdem/io/atomic_file.hpp"
#include "hopperdem/errors.hpp"
#include "hopperdem/session/scenario.hpp"
#include "hopperdem/measure/clogging.hpp"
#include "reproduce.hpp"

namespace hopperdem::app {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

json finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

std::vector<double> parse_orifices(const std::string& text) {
  std::vector<double> orifices;
  for (std::size_t begin = 0, end; begin <= text.size(); begin = end + 1) {
    end = text.find(',', begin);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(begin, end - begin);
    std::size_t used = 0;
    double value = NAN;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
    }
    if (item.empty() || used != item.size() || !(value > 0) || !std::isfinite(value))
      throw InputError(fmt::format("--orifice {}: '{}' is not a positive number (allowed: a list such as 3.5,4,4.5)",
                                   text, item));
    if (std::find(orifices.begin(), orifices.end(), value) != orifices.end())
      throw InputError(fmt::format("--orifice {}: {} is given twice", text, item));
    orifices.push_back(value);
  }
  if (orifices.size() < 2)
    throw InputError(fmt::format("--orifice {}: give two orifices or more (a list such as 3.5,4,4.5)", text));
  return orifices;
}

json clogging_report(const std::vector<Job>& jobs, const Summaries& s, int clogs_asked) {
  json runs = json::array();
  std::vector<double> ratio, mean;
  int dimension = 2;
  double diameter = 1;
  for (const Job& job : jobs) {
    const auto found = s.find(job.spec.name);
    json row = {{"run", job.spec.name}, {"directory", job.directory.string()}};
    if (found == s.end() || !found->second.contains("clogging")) {
      row["status"] = "unfinished";
      runs.push_back(row);
      continue;
    }
    const json& c = found->second["clogging"];
    const json& a = c["avalanches"];
    dimension = found->second.value("dimension", 2);
    diameter = c.value("mean_diameter", 1.0);
    const std::size_t clogs = c.value("clogs", std::size_t{0});
    row["status"] = clogs >= static_cast<std::size_t>(clogs_asked) ? "finished" : "fewer clogs than asked";
    row["orifice"] = c["orifice"];
    row["orifice_ratio"] = c["orifice_ratio"];
    row["clogs"] = clogs;
    row["avalanches"] = a;
    row["wall_seconds"] = found->second["performance"]["wall_seconds"];
    if (a["mean"].is_number() && a["mean"].get<double>() > 0) {
      ratio.push_back(c["orifice_ratio"].get<double>());
      mean.push_back(a["mean"].get<double>());
    }
    runs.push_back(row);
  }
  const PowerLawFit power = fit_power_law_divergence(ratio, mean);
  const ExponentialGrowthFit growth = fit_exponential_growth(ratio, mean, dimension);
  return {{"dimension", dimension},
          {"mean_diameter", diameter},
          {"clogs_asked", clogs_asked},
          {"runs", runs},
          {"fits",
           {{"power_law_divergence",
             {{"form", "<s> = A (R_c - R)^-gamma, R = B/d (Zuriguel et al. 2005)"},
              {"diverges", power.diverges},
              {"amplitude", finite(power.amplitude)},
              {"critical_ratio", finite(power.critical_ratio)},
              {"critical_orifice", finite(power.critical_ratio * diameter)},
              {"exponent", finite(power.exponent)},
              {"r2", finite(power.r2)},
              {"degrees_of_freedom", power.degrees_of_freedom}}},
            {"exponential_growth",
             {{"form", fmt::format("<s> = A exp(C R^{}), R = B/d (Thomas & Durian 2015)", dimension)},
              {"amplitude", finite(growth.amplitude)},
              {"rate", finite(growth.rate)},
              {"power", growth.power},
              {"r2", finite(growth.r2)},
              {"degrees_of_freedom", growth.degrees_of_freedom}}}}},
          {"note", "R2 of ln<s>; the power law has three parameters, so three orifices fit it exactly "
                   "(0 degrees of freedom) when ln<s> is convex in R: compare the fits over four orifices or more. "
                   "diverges = false: the least squares lie at R_c -> infinity, no finite critical orifice"}};
}

int clogging_study(const ClogStudyOptions& options, const fs::path& self) {
  const std::vector<double> orifices = parse_orifices(options.orifices);
  if (options.clogs < 2) throw InputError(fmt::format("--clogs {}: at least 2 (the first avalanche is left out)", options.clogs));
  const fs::path scenario = fs::absolute(options.scenario);
  std::vector<std::string> common = options.overrides;
  common.push_back("clogging.enabled=true");
  common.push_back(fmt::format("clogging.clogs={}", options.clogs));
  std::vector<Job> jobs;
  for (const double b : orifices) {
    RunSpec run{fmt::format("orifice-{}", b), scenario, common};
    run.overrides.push_back(fmt::format("hopper.orifice={}", b));
    io::load_scenario(scenario.string(), run.overrides);  // every run valid before any starts
    jobs.push_back({run, options.output_directory / "runs" / run.name});
  }
  fs::create_directories(options.output_directory);
  std::cout << fmt::format("clogging study: {} orifices of {}, {} clogs each, {} at a time, into {}\n",
                           jobs.size(), options.scenario.string(), options.clogs, options.runs.jobs,
                           options.output_directory.string());
  run_all(jobs, options.runs, self, scenario.parent_path());
  const Summaries s = load_summaries(jobs);
  const json report = clogging_report(jobs, s, options.clogs);

  std::string csv = "orifice,orifice_ratio,status,clogs,avalanches,mean,standard_error,median,tail_scale,tail_r2\n";
  int complete = 0;
  for (const json& row : report["runs"]) {
    if (!row.contains("avalanches")) {
      csv += fmt::format("{},,{},,,,,,,\n", row["run"].get<std::string>(), row["status"].get<std::string>());
      continue;
    }
    complete += row["status"] == "finished";
    const json& a = row["avalanches"];
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", row["orifice"].dump(), row["orifice_ratio"].dump(),
                       row["status"].get<std::string>(), row["clogs"].dump(), a["count"].dump(), a["mean"].dump(),
                       a["standard_error"].dump(), a["median"].dump(), a["exponential_tail"]["scale"].dump(),
                       a["exponential_tail"]["r2"].dump());
  }
  io::write_file_atomically(options.output_directory / "clogging.csv", csv);
  io::write_file_atomically(options.output_directory / "clogging.json", report.dump(2) + "\n");
  if (std::string message; !run_plot_script(project_directory(self), "plot_clogging.py", options.output_directory, &message))
    std::cerr << "warning: the study's picture: " << message << '\n';

  const json& fits = report["fits"];
  auto num = [](const json& v) { return v.is_number() ? v.get<double>() : NAN; };
  std::cout << fmt::format("orifice  B/d    clogs  mean avalanche (± s.e.)  tail scale (R²)\n");
  for (const json& row : report["runs"]) {
    if (!row.contains("avalanches")) {
      std::cout << fmt::format("{:<8} {}\n", row["run"].get<std::string>(), row["status"].get<std::string>());
      continue;
    }
    const json& a = row["avalanches"];
    std::cout << fmt::format("{:<8.4g} {:<6.3f} {:<6} {:>8.1f} ± {:<13.1f} {:.1f} ({:.3f}){}\n", num(row["orifice"]),
                             num(row["orifice_ratio"]), row["clogs"].get<std::size_t>(), num(a["mean"]),
                             num(a["standard_error"]), num(a["exponential_tail"]["scale"]),
                             num(a["exponential_tail"]["r2"]),
                             row["status"] == "finished" ? "" : "  (" + row["status"].get<std::string>() + ")");
  }
  const json& power = fits["power_law_divergence"];
  const json& growth = fits["exponential_growth"];
  if (power["diverges"].get<bool>())
    std::cout << fmt::format("power law   <s> = A (R_c - R)^-gamma: R_c = {:.4g} (B_c = {:.4g}), gamma = {:.3g}, "
                             "R2 = {:.4f} ({} dof)\n",
                             num(power["critical_ratio"]), num(power["critical_orifice"]), num(power["exponent"]),
                             num(power["r2"]), power["degrees_of_freedom"].get<int>());
  else
    std::cout << "power law   <s> = A (R_c - R)^-gamma: no finite R_c fits (ln<s> is not convex in B/d)\n";
  std::cout << fmt::format("exponential <s> = A exp(C R^{}): C = {:.4g}, R2 = {:.4f} ({} dof)\n", num(growth["power"]),
                           num(growth["rate"]), num(growth["r2"]), growth["degrees_of_freedom"].get<int>());
  std::cout << fmt::format("clogging.csv, clogging.json and clogging.png in {}/\n", options.output_directory.string());
  return complete == static_cast<int>(jobs.size()) ? 0 : 3;
}

}  // namespace hopperdem::app

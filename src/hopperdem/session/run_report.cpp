// The run's report: summary.json in the lines `hopperdem run` prints and run.log ends with.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <string>
#include <vector>

#include "hopperdem/session/run.hpp"

namespace hopperdem {

using json = nlohmann::ordered_json;

namespace {

// A heap's angle of repose in a line (a heap run discharges nothing: this replaces the rate).
std::string repose_line(const json& r) {
  const json& warnings = r["warnings"];
  if (!r["angle_mean"].is_number())
    return "not measured: " + (warnings.empty() ? std::string("no flank to fit") : warnings[0].get<std::string>());
  auto angle = [](const json& v) { return v.is_number() ? fmt::format("{:.1f}", v.get<double>()) : std::string("-"); };
  std::size_t flanks = 0;
  for (const auto& f : r["flanks"]) flanks += f["angle"].is_number();
  return fmt::format("{} degrees (sd {} over {} flanks; left {}, right {}), {}", angle(r["angle_mean"]),
                     angle(r["angle_spread"]), flanks, angle(r["angle_left"]), angle(r["angle_right"]),
                     r["free_standing"].get<bool>()
                         ? std::string(warnings.empty() ? "free-standing" : "free-standing, with warnings (below)")
                         : "not free-standing: " + (warnings.empty() ? std::string() : warnings[0].get<std::string>()));
}

// A rotating drum's angle of repose in a line (a drum discharges nothing: this replaces the rate).
std::string drum_line(const json& d) {
  const std::string froude = fmt::format("Fr = {:.3g}", d["froude"].get<double>());
  if (!d["angle_mean"].is_number())
    return fmt::format("not measured ({}): {}", froude,
                       d["warnings"].empty() ? std::string("no sample") : d["warnings"][0].get<std::string>());
  return fmt::format("{:.1f} degrees (sd {}, {} samples), {}, fill {:.2f}", d["angle_mean"].get<double>(),
                     d["angle_sd"].is_number() ? fmt::format("{:.1f}", d["angle_sd"].get<double>()) : std::string("-"),
                     d["samples"].get<std::size_t>(), froude, d["fill_fraction"].get<double>());
}

// A chute's flow in a line (a chute discharges nothing: this replaces the rate).
std::string chute_line(const json& c) {
  if (!c.contains("flow") || !c["flow"]["thickness"].is_number())
    return fmt::format("not measured at {:g} degrees ({} samples)", c["angle"].get<double>(),
                       c["samples"].get<std::uint64_t>());
  const auto& f = c["flow"];
  const auto& t = c["base_traction"];
  return fmt::format("{:g} degrees: {:.3g} sigma deep, bulk solid fraction {:.3f}, mean velocity {:.3g}, base "
                     "shear/normal {} (tan = {:.4f}), {} samples",
                     c["angle"].get<double>(), f["thickness"].get<double>(), f["bulk_solid_fraction"].get<double>(),
                     f["mean_velocity"].get<double>(),
                     t["shear_over_normal"].is_number() ? fmt::format("{:.4f}", t["shear_over_normal"].get<double>())
                                                        : std::string("-"),
                     c["tan_angle"].get<double>(), c["samples"].get<std::uint64_t>());
}

// Where the wall clock went: the engine's stages and, beyond them, the outputs and measurements.
std::string stages_line(const json& performance) {
  const auto& st = performance["stage_seconds"];
  double engine = 0;
  for (const auto& seconds : st) engine += seconds.get<double>();
  const double wall = performance["wall_seconds"].get<double>(), outside = std::max(0.0, wall - engine);
  return fmt::format("neighbours {:.1f} s, pair forces {:.1f} s, wall forces {:.1f} s, integration {:.1f} s, "
                     "bookkeeping {:.1f} s; outputs and measurements {:.1f} s ({:.0f} %)",
                     st["neighbors"].get<double>(), st["pair_forces"].get<double>(), st["wall_forces"].get<double>(),
                     st["integration"].get<double>(), st["bookkeeping"].get<double>(), outside,
                     wall > 0 ? 100.0 * outside / wall : 0.0);
}

// The flow pattern in a line: the verdict, where the bed rests on the wall, and Jenike's.
std::string flow_pattern_line(const json& f) {
  std::string out = f["verdict"].get<std::string>();
  if (out == "no flow") return out + fmt::format(" (the outlet's mean speed {:.3g})", f["outlet_speed"].get<double>());
  std::vector<std::string> where;
  for (const auto& w : f["stagnant_wall"])
    where.push_back(fmt::format("{}z {:.1f} to {:.1f}", w["side"].get<int>() < 0 ? "left " : "",
                                w["from"][1].get<double>(), w["to"][1].get<double>()));
  out += fmt::format(": {:.0f} % of the wall stagnant{}, {:.0f} % of the bed", 100 * f["stagnant_wall_fraction"].get<double>(),
                     where.empty() ? std::string() : fmt::format(" ({})", fmt::join(where, ", ")),
                     100 * f["stagnant_fraction"].get<double>());
  if (f.contains("jenike"))
    out += fmt::format("; Jenike's boundary: {} (critical half-angle {:.1f} degrees)",
                       f["jenike"]["verdict"].get<std::string>(), f["jenike"]["critical_half_angle"].get<double>());
  return out;
}

// The arch that stopped the flow in a line.
std::string arch_line(const json& a) {
  return fmt::format("{} at t = {:.2f} (flow stopped at {:.2f}): {} particles, span {:.3g} sigma, crown {:.3g} sigma over "
                     "the outlet, B/d = {:.3g} ({} R_c = {:.3g}), {} particles left inside",
                     a["cohesive"].get<bool>() ? "cohesive arch" : "arch (clog)", a["found"].get<double>(),
                     a["flow_stopped"].get<double>(), a["count"].get<std::size_t>(),
                     a.value("span_largest", a["span"].get<double>()), a["height"].get<double>(),
                     a["orifice_ratio"].get<double>(), a["cohesive"].get<bool>() ? "above" : "not above",
                     a["critical_ratio"].get<double>(), a["remaining"].get<std::uint64_t>());
}

}  // namespace

std::string format_report(const json& summary) {
  const auto& d = summary["discharge"];
  const auto& p = summary["particles"];
  const json* si = summary.contains("si") ? &summary["si"] : nullptr;
  std::string rate = d["mean_rate"].is_number()
                         ? fmt::format("{:.4g} m/sqrt(sigma/g){} over t = {:.2f} to {:.2f} ({} particles)",
                                       d["mean_rate"].get<double>(),
                                       si ? fmt::format(" ({:.4g} kg/s)", (*si)["discharge_rate_kg_per_s"].get<double>()) : "",
                                       d["window"]["start"].get<double>(), d["window"]["end"].get<double>(),
                                       d["window"]["events"].get<std::size_t>())
                         : std::string("not measured (too few particles left in the window)");
  std::string out = summary.contains("repose") ? "angle of repose  " + repose_line(summary["repose"]) + "\n"
                    : summary.contains("drum")   ? "drum's angle     " + drum_line(summary["drum"]) + "\n"
                    : summary.contains("chute")  ? "chute            " + chute_line(summary["chute"]) + "\n"
                                                 : "discharge rate   " + rate + "\n";
  if (summary.contains("arch")) out += "arch             " + arch_line(summary["arch"]) + "\n";
  out += fmt::format(
      "particles        {} inserted, {} discharged, {} remaining\n"
      "speed            {:.3g} particle-steps/s ({:.1f} s wall clock, {} steps)\n",
      p["inserted"].get<std::uint64_t>(), p["discharged"].get<std::uint64_t>(),
      p["remaining"].get<std::uint64_t>(), summary["performance"]["particle_steps_per_second"].get<double>(),
      summary["performance"]["wall_seconds"].get<double>(), summary["performance"]["steps"].get<std::uint64_t>());
  out += "stages           " + stages_line(summary["performance"]) + "\n";
  if (summary.contains("flow_pattern")) out += "flow pattern     " + flow_pattern_line(summary["flow_pattern"]) + "\n";
  if (summary.contains("warnings"))
    for (const auto& line : summary["warnings"]) out += "warning          " + line.get<std::string>() + "\n";
  return out;
}

}  // namespace hopperdem

#include "hopperdem/session/run_summary.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "hopperdem/measure/clogging.hpp"
#include "hopperdem/measure/repose.hpp"
#include "hopperdem/sim/time_step.hpp"
#include "hopperdem/measure/residence.hpp"
#include "hopperdem/measure/segregation.hpp"
#include "hopperdem/session/run.hpp"
#include "hopperdem/session/run_files.hpp"

namespace hopperdem {

using json = nlohmann::ordered_json;

DischargeRate mean_discharge_rate(const std::vector<double>& times, const std::vector<double>& masses, double open,
                                  double skip, double end_fraction, double mass_at_open) {
  DischargeRate result;
  result.window_start = open + skip;
  double cumulative = 0, sum_t = 0, sum_m = 0, sum_tt = 0, sum_tm = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    cumulative += masses[k];
    if (times[k] < result.window_start) continue;
    ++n;
    sum_t += times[k];
    sum_m += cumulative;
    sum_tt += times[k] * times[k];
    sum_tm += times[k] * cumulative;
    result.window_end = times[k];
    if (cumulative >= end_fraction * mass_at_open) {
      result.reached_end = true;
      break;
    }
  }
  result.events = n;
  const double denominator = n * sum_tt - sum_t * sum_t;
  if (n >= 10 && denominator > 0) {
    result.valid = true;
    result.rate = (n * sum_tm - sum_t * sum_m) / denominator;
  }
  return result;
}

namespace {

// What the walls are: the kind; a mesh's built-in shape and surfaces (triangles, the gate's
// index: the surface numbers of walls.vtp).
json container_summary(const Settings& s) {
  nlohmann::json c = {{"kind", kContainerKindNames[static_cast<std::size_t>(s.container)]}};
  if (s.container != ContainerKind::mesh) return c;
  c["shape"] = kBuiltinShapeNames[static_cast<std::size_t>(s.mesh_shape.kind)];
  c["gate"] = nullptr;
  for (std::size_t k = 0; k < s.mesh_surfaces.size(); ++k) {
    c["surfaces"].push_back({{"name", s.mesh_surfaces[k].name},
                             {"triangles", s.mesh_surfaces[k].mesh.triangles.size()},
                             {"gate", s.mesh_surfaces[k].gate}});
    if (s.mesh_surfaces[k].gate) c["gate"] = k;
  }
  return c;
}

// A scenario with physical scales (units.*): its main results in SI beside the reduced ones.
json si_summary(const json& summary, const PhysicalUnits& u) {
  json si = {{"scales", {{"sigma_m", u.diameter},
                         {"mass_kg", u.mass()},
                         {"time_s", u.time()},
                         {"velocity_m_per_s", u.diameter / u.time()},
                         {"force_N", u.force()},
                         {"stress_Pa", u.stress()},
                         {"note", "one reduced unit in SI: sigma the largest diameter, m the mass of a sphere of diameter "
                                  "sigma at units.density, sqrt(sigma/g), sqrt(g sigma), mg, mg/sigma^2"}}}};
  const json& rate = summary["discharge"]["mean_rate"];
  si["discharge_rate_kg_per_s"] = rate.is_number() ? json(rate.get<double>() * u.mass_rate()) : json(nullptr);
  si["discharged_mass_kg"] = summary["discharge"]["discharged_mass"].get<double>() * u.mass();
  if (summary.contains("theory") && summary["theory"].contains("beverloo"))
    si["beverloo_rate_kg_per_s"] = summary["theory"]["beverloo"]["rate"].get<double>() * u.mass_rate();
  for (const auto& [phase, t] : summary["phases"].items())
    if (t.is_number()) si["phases_s"][phase] = t.get<double>() * u.time();
  if (summary.contains("wall_stress"))
    for (const auto& [window, w] : summary["wall_stress"].items())
      if (w.is_object() && w.contains("mean_normal_stress"))
        si["wall_mean_normal_stress_Pa"][window] = w["mean_normal_stress"].get<double>() * u.stress();
  return si;
}

// Every warning of the run in one list, for summary.json and the report: the scenario's, the log's, the
// measurements' own ("repose: ..."), and what a discharge that ended too early leaves.
json run_warnings(const json& summary, const DischargeRate& rate, const Settings& s, bool arched,
                  const std::vector<std::string>& input_warnings) {
  json warnings = input_warnings;
  for (const auto& line : summary["log"]) {
    const std::string text = line.get<std::string>();
    if (const auto at = text.find("warning: "); at != std::string::npos) warnings.push_back(text.substr(at + 9));
  }
  for (const char* block : {"repose", "drum", "chute", "flow_pattern"})
    if (summary.contains(block) && summary[block].contains("warnings"))
      for (const auto& w : summary[block]["warnings"]) warnings.push_back(fmt::format("{}: {}", block, w.get<std::string>()));
  const bool discharges = !summary.contains("repose") && !summary.contains("drum") && !summary.contains("chute");
  if (!discharges || summary["status"] != "finished" || arched) return warnings;
  const auto& p = summary["particles"];
  const double inserted = p["inserted"].get<double>(), remaining = p["remaining"].get<double>();
  if (rate.valid && !rate.reached_end)
    warnings.push_back(fmt::format("the rate's window ended with the run at time.stop = {:g}, before {} of the mass "
                                   "inside at t_open had left: raise time.stop (a run ends by itself once the hopper is empty)",
                                   s.stop, s.rate_end_fraction));
  if (inserted > 0 && remaining > 0.5 * inserted)
    warnings.push_back(fmt::format("the run ended at time.stop = {:g} with {:.0f} of {:.0f} particles ({:.0f} %) still "
                                   "inside: raise time.stop (a run ends by itself once the hopper is empty)",
                                   s.stop, remaining, inserted, 100.0 * remaining / inserted));
  return warnings;
}

}  // namespace

double free_flowing_critical_ratio(int dimension) { return dimension == 3 ? 4.94 : 4.0; }

json arch_summary(const ArchEvent& arch, const Settings& s) {
  const ArchShape& a = arch.shape;
  const double d = s.sizes.mean_diameter(), ratio = s.hopper.orifice / d;
  const double critical = free_flowing_critical_ratio(s.dimension);
  json block = {{"found", arch.found},
                {"flow_stopped", arch.flow_stopped},
                {"remaining", arch.remaining},
                {"particles", a.particles},
                {"count", a.particles.size()},
                {"span", a.span},
                {"extent_x", {a.lower[0], a.upper[0]}}};
  if (s.dimension == 3) {
    block["span_y"] = a.span_y;
    block["extent_y"] = {a.lower[1], a.upper[1]};
    block["span_largest"] = std::max(a.span, a.span_y);
  }
  block["height"] = a.height;
  block["orifice"] = s.hopper.orifice;
  block["mean_diameter"] = d;
  block["orifice_ratio"] = ratio;
  block["critical_ratio"] = critical;
  block["cohesive"] = ratio > critical;
  block["stopped_run"] = s.stop_on_arch;
  block["note"] = fmt::format(
      "the flow arrested (nothing out for clogging.quiet_time, mean kinetic energy per particle below "
      "clogging.kinetic_energy) over particles spanning the opening; particles: the lowest covering each probe "
      "column of the opening (every {} sigma); span: their extent along x, edge to edge (extent_x: its edges){}; height: the highest of "
      "their centres over the outlet plane (the crown); cohesive: B/d above the free-flowing critical ratio R_c = {} "
      "({}), beyond which free-flowing grains do not clog",
      kArchProbeSpacing, s.dimension == 3 ? " (span_y, extent_y: along y; span_largest: the larger)" : "", critical,
      s.dimension == 3 ? "spheres, Zuriguel et al., PRE 71, 051303, 2005"
                       : "discs, To, Lai & Pak, PRL 86, 71, 2001; Janda et al., EPL 84, 44002, 2008");
  return block;
}

ArchEvent arch_from_summary(const json& block) {
  ArchEvent arch;
  arch.found = block.at("found").get<double>();
  arch.flow_stopped = block.at("flow_stopped").get<double>();
  arch.remaining = block.at("remaining").get<std::uint64_t>();
  arch.shape.particles = block.at("particles").get<std::vector<ParticleId>>();
  arch.shape.span = block.at("span").get<double>();
  arch.shape.span_y = block.value("span_y", 0.0);
  for (int k = 0; k < 2; ++k) {
    const char* key = k == 0 ? "extent_x" : "extent_y";
    if (!block.contains(key)) continue;
    arch.shape.lower[k] = block.at(key).at(0).get<double>();
    arch.shape.upper[k] = block.at(key).at(1).get<double>();
  }
  arch.shape.height = block.at("height").get<double>();
  return arch;
}

template <int D>
json run_summary(const Settings& s, const Simulation<D>& sim, const RunMeasurements<D>& measurements,
                 const SummaryContext& context) {
  const std::string& status = context.status;
  std::vector<double> times, masses;
  for (const auto& e : sim.discharge_events()) {
    times.push_back(e.time);
    masses.push_back(e.mass);
  }
  const DischargeRate rate =
      mean_discharge_rate(times, masses, s.open, s.rate_skip, s.rate_end_fraction, sim.inside_mass_at_open());
  const double wall = context.wall_seconds;
  const StageTimes& st = sim.stage_times();
  json summary;
  summary["status"] = status;
  if (status == "interrupted")
    summary["checkpoint"] = {{"file", kCheckpointFile},
                             {"time", sim.time()},
                             {"resume", fmt::format("hopperdem resume {}", context.directory.string())}};
  if (!context.resumed_at.empty()) summary["resumed_at"] = context.resumed_at;
  summary["discharge"] = {
      {"mean_rate", rate.valid ? json(rate.rate) : json(nullptr)},
      {"rate_unit", "m per sqrt(sigma/g)"},
      {"window", {{"start", rate.window_start}, {"end", rate.window_end}, {"events", rate.events},
                  {"rule", fmt::format("least-squares slope of discharged mass from t_open + {} until {} of the "
                                       "mass inside at t_open has left",
                                       s.rate_skip, s.rate_end_fraction)}}},
      {"discharged_mass", sim.discharged_mass()},
      {"mass_inside_at_open", sim.inside_mass_at_open()}};
  summary["particles"] = {{"inserted", sim.inserted()},
                          {"discharged", sim.discharge_events().size()},
                          {"remaining", sim.particles_inside()},
                          {"insertion_shortfall", sim.insertion_shortfall()}};
  {  // each species' count in and out, and its share of the mass discharged
    const auto& inserted = sim.inserted_by_species();
    std::vector<std::uint64_t> out(inserted.size(), 0);
    std::vector<double> mass(inserted.size(), 0.0);
    for (const auto& e : sim.discharge_events()) {
      if (static_cast<std::size_t>(e.species) >= out.size()) continue;
      ++out[e.species];
      mass[e.species] += e.mass;
    }
    json species = json::array();
    for (std::size_t k = 0; k < inserted.size(); ++k)
      species.push_back({{"species", k},
                         {"diameter", s.sizes.kind == SizeKind::discrete && k < s.sizes.sizes.size()
                                          ? json(s.sizes.sizes[k])
                                          : json(nullptr)},
                         {"inserted", inserted[k]},
                         {"discharged", out[k]},
                         {"discharged_mass", mass[k]}});
    summary["particles"]["species"] = species;
  }
  summary["residence"] = residence_summary(sim.discharge_events(), s.open);
  summary["phases"] = {{"fill_end", sim.fill_end_time()},
                       {"open", s.open},
                       {"stop", s.stop},
                       {"end", sim.time()}};
  summary["contacts"] = {{"damping_limited", sim.engine().global_damping_limited_total()}};
  if (!std::holds_alternative<NoCohesion>(s.cohesion)) {
    const BondNumbers bo = bond_numbers(s);
    summary["cohesion"] = {{"model", std::visit([](const auto& m) { return std::string(m.name); }, s.cohesion)},
                           {"bond_number", bo.pair},
                           {"wall_bond_number", bo.wall},
                           {"mean_diameter", bo.diameter},
                           {"note", "Bo = F_max/(m g): the largest attraction (JKR: 3/2 pi Gamma R*; a bridge: "
                                    "2 pi R gamma cos(theta) at touch) over the weight of a particle of the mean diameter"}};
  }
  summary["dimension"] = D;
  summary["container"] = container_summary(s);
  summary["hopper"] = {{"diameter", s.hopper.diameter},
                       {"orifice", s.hopper.orifice},
                       {"half_angle", s.hopper.half_angle},
                       {"height", s.hopper.height},
                       {"transition_height", sim.container().transition_height()}};
  measurements.add_to_summary(summary, rate.valid ? rate.rate : 0.0);
  if (is_mixture(s.sizes))
    summary["segregation"]["discharge"] =
        discharge_segregation<D>(sim.discharge_events(), s.sizes, sim.inserted_by_species());
  if (s.clogging.enabled) {
    summary["clogging"] =
        clogging_summary(sim.clogs(), s.hopper.orifice, s.sizes.mean_diameter(), s.clogging.clogs);
  }
  if (sim.arch()) summary["arch"] = arch_summary(*sim.arch(), s);  // only then: other runs' summaries as before
  if (pours_heap(s)) {  // the heap as it stands: at the end of a run, its final state
    const Engine<D>& engine = sim.engine();
    const Particles<D> gathered = engine.ranks() > 1 ? engine.gather_particles() : Particles<D>{};
    const Repose repose = measure_repose(engine.ranks() > 1 ? gathered : sim.particles(), s.box,
                                         s.sizes.mean_diameter(), s.fill.bed_speed);
    summary["repose"] = repose_json(repose, sim.time());
  }
  if (auto drum = measurements.drum_summary(sim.time())) summary["drum"] = std::move(*drum);
  summary["performance"] = {{"particle_steps_per_second", sim.particle_steps() / std::max(wall, 1e-9)},
                            {"wall_seconds", wall},
                            {"steps", sim.step_count()},
                            {"particle_steps", sim.particle_steps()},
                            {"neighbor_rebuilds", sim.neighbors().rebuilds()},
                            {"contact_list_refreshes", sim.neighbors().contact_refreshes()},
                            {"stage_seconds",
                             {{"neighbors", st.neighbors},
                              {"pair_forces", st.pair_forces},
                              {"wall_forces", st.wall_forces},
                              {"integration", st.integration},
                              {"bookkeeping", st.bookkeeping}}}};
  const Engine<D>& engine = sim.engine();
  const DomainBalance balance = engine.global_balance();
  // Each rank's time in the engine's stages (the neighbours' include the ghost exchange).
  const StageTimes& own = engine.stage_times();
  const std::vector<double> busy =
      engine.gathered(std::vector<double>{own.neighbors + own.pair_forces + own.wall_forces + own.integration});
  const double held = std::max(1.0, static_cast<double>(engine.global_count()));
  summary["parallel"] = {{"ranks", engine.ranks()},
                         {"threads_per_rank", sim.threads()},
                         {"imbalance", balance.imbalance},
                         {"recuts", balance.recuts},
                         {"migrated", balance.migrated},
                         {"ghost_fraction", balance.ghosts / held},
                         {"bytes_sent_per_step", static_cast<double>(balance.bytes_sent) /
                                                     std::max<std::uint64_t>(1, sim.step_count())},
                         {"note", "stage_seconds are rank 0's; imbalance: the largest work of a rank (particles and contact-list entries) over "
                                  "the mean, at the last list rebuild; ghost_fraction: ghosts over particles held, "
                                  "at the end; bytes_sent_per_step: all ranks, ghosts and migration"}};
  // wall-clock times belong with the performance (a resumed run's differ)
  summary["performance"]["busy_seconds_per_rank"] = busy;
  summary["performance"]["busy_note"] =
      "each rank's seconds in the engine's stages: neighbours (with the ghost exchange), forces, integration";
  if (s.units.given()) summary["si"] = si_summary(summary, s.units);
  summary["log"] = sim.log();
  summary["warnings"] = run_warnings(summary, rate, s, sim.arch().has_value(), context.input_warnings);
  return summary;
}

template json run_summary(const Settings&, const Simulation<2>&, const RunMeasurements<2>&, const SummaryContext&);
template json run_summary(const Settings&, const Simulation<3>&, const RunMeasurements<3>&, const SummaryContext&);

}  // namespace hopperdem

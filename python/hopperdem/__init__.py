"""hopperdem: discrete element simulation of the filling, settling and discharge of hoppers.

    import hopperdem
    scenario = hopperdem.Scenario.load("examples/paper-2d-ff.toml").set("hopper.orifice", 8)
    sim = hopperdem.Simulation(scenario, out="results/b8")
    sim.run_until(time=10)
    sim.particles.position          # read-only numpy view, (particles, dimension)
    summary = sim.run()             # summary.json's contents

The API and the examples are in docs/python.md.
"""
from ._core import (CheckpointError, InputError, OutputError, ParticleArrays, Scenario, Simulation,
                    SimulationError, __version__, fit_beverloo, particle_density)

__all__ = ["Scenario", "Simulation", "ParticleArrays", "InputError", "CheckpointError", "SimulationError",
           "OutputError", "fit_beverloo", "particle_density", "__version__"]

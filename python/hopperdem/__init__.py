"""hopperdem: discrete element simulation of the filling, settling and discharge of hoppers.

    import hopperdem
    scenario = hopperdem.Scenario.load("examples/paper-2d-ff.toml").set("hopper.orifice", 8)
    sim = hopperdem.Simulation(scenario, out="results/b8")
    sim.run_until(time=10)
    sim.particles.position          # read-only numpy view, (particles, dimension)
    summary = sim.run()             # summary.json's contents
    run = hopperdem.read_run("results/b8")   # its files as pandas DataFrames and numpy arrays
    engine = hopperdem.Engine(scenario)      # the engine itself, for an experiment of one's own

The API and the examples are in docs/python.md.
"""
from ._core import (CheckpointError, Engine, InputError, OutputError, ParticleArrays, Scenario, Simulation,
                    SimulationError, __version__, fit_beverloo, particle_density)


def read_run(folder):
    """A run's folder: its summary, tables (pandas DataFrames), snapshots and fields (hopperdem.runs.Run)."""
    from .runs import read_run as read  # pandas, only when asked for
    return read(folder)


__all__ = ["read_run", "Scenario", "Simulation", "Engine", "ParticleArrays", "InputError", "CheckpointError",
           "SimulationError", "OutputError", "fit_beverloo", "particle_density", "__version__"]

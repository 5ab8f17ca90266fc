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
                    SimulationError, __source_dir__, __version__, fit_beverloo, particle_density)


def _warn_if_another_checkout():
    """scripts/setup.sh puts its own build on Python's path: imported from inside another
    checkout, this module is not that checkout's code, which is said rather than left silent."""
    import os
    import warnings
    from pathlib import Path
    here = Path.cwd().resolve()
    for folder in (here, *here.parents):
        if (folder / "scripts" / "setup.sh").is_file() and (folder / "src" / "hopperdem").is_dir():
            if folder != Path(__source_dir__).resolve() and not os.environ.get("HOPPERDEM_QUIET_IMPORT"):
                warnings.warn(f"hopperdem: this module is the build of {__source_dir__}, not of the checkout "
                              f"you are in ({folder}); `bash scripts/setup.sh` there makes it that checkout's",
                              stacklevel=3)
            return


_warn_if_another_checkout()


def read_run(folder):
    """A run's folder: its summary, tables (pandas DataFrames), snapshots and fields (hopperdem.runs.Run)."""
    from .runs import read_run as read  # pandas, only when asked for
    return read(folder)


__all__ = ["read_run", "Scenario", "Simulation", "Engine", "ParticleArrays", "InputError", "CheckpointError",
           "SimulationError", "OutputError", "fit_beverloo", "particle_density", "__version__"]

"""Fixtures of the Python module's tests: a small, quick 2D hopper, the command line beside it."""
import os
import pathlib
import subprocess

import pytest

import hopperdem

SOURCE = pathlib.Path(os.environ.get("HOPPERDEM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = pathlib.Path(os.environ.get("HOPPERDEM_BINARY", SOURCE / "build" / "hopperdem"))

# The command-line tests' small hopper (tests/test_cli.cpp): 60 discs, open at 4, stop at 9.
SMALL_HOPPER = """[simulation]
dimension = 2
[particles]
count = 60
[hopper]
diameter = 10
orifice = 6
height = 20
[time]
open = 4
stop = 9
[fill]
rate = 40
[output]
snapshot_interval = 2
snapshot_csv = true
"""


@pytest.fixture
def small_hopper(tmp_path):
    """The small hopper's scenario file."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL_HOPPER)
    return path


def run_command_line(*args):
    """hopperdem ARGS..., checked; returns its output."""
    result = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


# What two runs of the same scenario must share byte for byte (run.json holds the start time,
# summary.json the wall-clock times).
def result_files(folder):
    folder = pathlib.Path(folder)
    names = ["timeseries.csv", "discharge.csv", "slices.csv", "wall_stress.csv", "snapshots.csv", "particles.pvd"]
    names += sorted(str(p.relative_to(folder)) for p in (folder / "snapshots").iterdir())
    return {name: (folder / name).read_bytes() for name in names}

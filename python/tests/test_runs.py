"""hopperdem.read_run: a run folder's files as DataFrames and arrays, checked against what the
files and the run's physics say independently of the reader."""
import json

import numpy as np
import pandas
import pytest

import hopperdem
from conftest import SMALL_HOPPER, run_command_line
from hopperdem.runs import _snapshot_vtp


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """The small hopper run by the command line (CSV snapshots beside the VTK ones)."""
    folder = tmp_path_factory.mktemp("run")
    scenario = folder / "small.toml"
    scenario.write_text(SMALL_HOPPER)
    run_command_line("run", scenario, "--out", folder / "out", "--no-plot", "--quiet")
    return folder / "out"


def test_summary_and_settings_are_the_json_files(run_folder):
    run = hopperdem.read_run(run_folder)
    assert run.summary == json.loads((run_folder / "summary.json").read_text())
    assert run.settings["time"]["stop"] == 9
    assert run.settings["simulation"]["dimension"] == 2


def test_tables_hold_the_rows_the_run_counted(run_folder):
    run = hopperdem.read_run(run_folder)
    assert len(run.discharge) == run.summary["particles"]["discharged"]
    assert run.discharge["mass"].sum() == pytest.approx(run.summary["discharge"]["discharged_mass"], rel=1e-12)
    assert run.timeseries["time"].iloc[-1] == pytest.approx(9.0)
    assert list(run.timeseries.columns[:3]) == ["time", "phase", "particles_inside"]
    assert set(run.wall_stress["window"]) == {"static", "dynamic"}
    assert {"solid_fraction", "coordination"} <= set(run.slices.columns)
    assert run.clogs.empty  # no clogging study, no clogs.csv
    assert isinstance(run.timeseries, pandas.DataFrame)


def test_binary_snapshots_read_as_their_csv_twins(run_folder):
    """The .vtp (base64 binary) and the .csv of each snapshot are written apart: the same particles."""
    snapshots = hopperdem.read_run(run_folder).snapshots
    assert len(snapshots) == 7 and list(snapshots.times) == [0, 0.75, 2, 4, 6, 8, 9]  # 0.75: mid-filling
    for i in range(len(snapshots)):
        binary = _snapshot_vtp(run_folder / "snapshots" / f"snapshot_{i:05}.vtp", 2)
        text = pandas.read_csv(run_folder / "snapshots" / f"snapshot_{i:05}.csv")
        assert list(binary.columns) == list(text.columns)
        assert np.array_equal(binary[["id", "species"]], text[["id", "species"]])
        assert np.allclose(binary.to_numpy(), text.to_numpy(), rtol=1e-12, atol=1e-300)  # the CSV's 15 digits
    assert snapshots.at(4.1).equals(snapshots[3])  # t = 4
    assert len(snapshots.contacts(2)) > 0


def test_fields_are_on_their_grid_with_the_particles_density(run_folder):
    fields = hopperdem.read_run(run_folder).fields
    assert set(fields) == {"static", "dynamic"}
    grid = fields["static"]
    assert grid["density"].shape == (len(grid.y), len(grid.x))
    assert grid["velocity"].shape == grid["density"].shape + (3,)
    assert grid["stress"].shape == grid["density"].shape + (3, 3)
    inside = grid["solid_fraction"] > 0
    assert inside.sum() > 10
    # density = solid fraction x the particles' material density (4/pi in 2D)
    assert np.allclose(grid["density"][inside] / grid["solid_fraction"][inside], hopperdem.particle_density(2),
                       rtol=1e-12)
    # the grid's first centre is half a cell in from the hopper's wall (diameter 10)
    assert grid.x[0] == pytest.approx(-5 + grid.spacing[0] / 2)


def test_a_folder_that_is_no_run_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="holds no run.json"):
        hopperdem.read_run(tmp_path)
    with pytest.raises(FileNotFoundError, match="is not a folder"):
        hopperdem.read_run(tmp_path / "missing")

"""The examples in examples/python/ run and give what they promise, on small hoppers."""
import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import SOURCE

# A flat-bottomed 2D bin of 400 discs: the Beverloo regime at B = 4 to 7 discs, quickly.
SWEEP_HOPPER = """[simulation]
dimension = 2
[particles]
count = 400
[hopper]
diameter = 24
orifice = 5
half_angle = 90
height = 40
[time]
open = 12
stop = 30
[fill]
rate = 80
"""


def run_example(name, *args):
    result = subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / name), *map(str, args)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_the_beverloo_sweep_fits_the_rates(tmp_path):
    scenario = tmp_path / "bin.toml"
    scenario.write_text(SWEEP_HOPPER)
    output = run_example("beverloo_sweep.py", scenario, "--orifices", "4,5,6,7", "--out", tmp_path / "sweep")
    assert "Beverloo: C = " in output
    report = json.loads((tmp_path / "sweep" / "beverloo.json").read_text())
    rates = [run["rate"] for run in report["runs"]]
    assert len(rates) == 4 and all(r > 0 for r in rates) and np.all(np.diff(rates) > 0)
    fit = report["fit"]
    assert fit["r2"] > 0.95
    assert 0.3 < fit["coefficient"] < 3 and -1 < fit["k"] < 3  # Beverloo's law, not a line through anything
    assert (tmp_path / "sweep" / "beverloo.png").stat().st_size > 10_000


def test_the_bed_picture_is_drawn(tmp_path):
    scenario = tmp_path / "bin.toml"
    scenario.write_text(SWEEP_HOPPER.replace("count = 400", "count = 150").replace("open = 12", "open = 5")
                        .replace("stop = 30", "stop = 10"))
    output = run_example("plot_bed.py", scenario, "--out", tmp_path / "bed")
    assert "wrote" in output
    assert (tmp_path / "bed" / "bed.png").stat().st_size > 20_000


# The engine's examples, as they are (each well under a minute): what each promises.
def test_the_indenter_meets_a_force_growing_with_depth(tmp_path):
    output = run_example("indenter.py", "--out", tmp_path)
    report = json.loads((tmp_path / "indenter.json").read_text())
    depth, force = np.array(report["depth"]), np.array(report["force"])
    assert force[0] == 0  # it starts clear of the bed
    shallow, deep = force[(depth > 0) & (depth < 1)].mean(), force[depth > 2].mean()
    assert 0 < shallow < deep and report["slope"] > 20  # the bed bears it more the deeper it goes
    assert depth[-1] == pytest.approx(3.0, abs=0.05)
    assert "wrote" in output and (tmp_path / "indenter.png").stat().st_size > 20_000


def test_the_dropped_sphere_digs_a_crater_and_stops(tmp_path):
    run_example("crater.py", "--out", tmp_path)
    report = json.loads((tmp_path / "crater.json").read_text())
    track = np.array(report["track"])
    assert report["penetration"] > 0.5 and report["crater_depth"] > 0.3
    assert abs(track[-1, 2]) < 0.5  # at rest, or nearly, in the crater it dug (from 15 at impact)
    assert (tmp_path / "crater.png").stat().st_size > 20_000


def test_the_shear_box_gives_a_friction_angle(tmp_path):
    run_example("shear_box.py", "--out", tmp_path)
    report = json.loads((tmp_path / "shear_box.json").read_text())
    # discs of mu = 0.6: a bulk angle well below atan(0.6) = 31 degrees and well above none (2D
    # discs roll: Rothenburg & Bathurst's 20-25 degrees)
    assert 12 < report["phi_residual"] <= report["phi_peak"] < 31
    assert (tmp_path / "shear_box.png").stat().st_size > 20_000

"""The run from Python: the command line's bytes however it is driven, the arrays, checkpoints."""
import csv
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import hopperdem
from conftest import SOURCE, result_files, run_command_line


def test_run_writes_the_command_lines_bytes(small_hopper, tmp_path):
    run_command_line("run", small_hopper, "--out", tmp_path / "cli", "--no-plot", "--quiet")
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path / "py")
    summary = sim.run()
    assert summary["status"] == "finished" and sim.finished and sim.phase == "done"
    expected, actual = result_files(tmp_path / "cli"), result_files(tmp_path / "py")
    assert expected.keys() == actual.keys()
    for name in expected:
        assert expected[name] == actual[name], f"{name} differs"
    assert not (tmp_path / "py" / "checkpoint.bin").exists()
    import json
    on_disk = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert on_disk["discharge"] == summary["discharge"] and on_disk["particles"] == summary["particles"]
    assert summary.keys() == on_disk.keys()


def test_mixed_precision_writes_the_command_lines_bytes(small_hopper, tmp_path):
    """simulation.precision = "mixed" from Python: the command line's mixed run, not the double one."""
    run_command_line("run", small_hopper, "--out", tmp_path / "cli", "--no-plot", "--quiet",
                     "--set", "simulation.precision=mixed")
    run_command_line("run", small_hopper, "--out", tmp_path / "double", "--no-plot", "--quiet")
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper).set("simulation.precision", "mixed"),
                               out=tmp_path / "py")
    assert sim.run()["status"] == "finished"
    expected, actual = result_files(tmp_path / "cli"), result_files(tmp_path / "py")
    for name in expected:
        assert expected[name] == actual[name], f"{name} differs"
    assert expected["timeseries.csv"] != result_files(tmp_path / "double")["timeseries.csv"]


def test_stepping_in_pieces_changes_no_bit(small_hopper, tmp_path):
    """step(n), run_until and a callback cut the run anywhere: the outputs stay the command line's."""
    run_command_line("run", small_hopper, "--out", tmp_path / "cli", "--no-plot", "--quiet")
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path / "py")
    while sim.time < 2.5:
        assert sim.step(37)
        sim.contacts  # every contact of the 37th step recorded
    assert sim.run_until(time=4.7) and abs(sim.time - 4.7) < 1e-9
    start, calls = sim.step_count, []
    sim.run(callback=lambda s: calls.append(s.step_count), every=250)
    assert len(calls) > 3 and np.all(np.diff([start] + calls) == 250)
    expected, actual = result_files(tmp_path / "cli"), result_files(tmp_path / "py")
    for name in expected:
        assert expected[name] == actual[name], f"{name} differs"


def test_arrays_are_the_engines_state(small_hopper, tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path)
    sim.run_until(time=2)  # the snapshot at t = 2 is written at this step
    p = sim.particles
    n = len(p)
    assert p.position.shape == (n, 2) and p.velocity.shape == (n, 2) and p.angular_velocity.shape == (n,)
    assert p.id.dtype == np.uint64 and p.diameter.dtype == np.float64 and p.species.dtype == np.int32
    # the snapshot CSV prints each double so that it reads back exactly
    with open(tmp_path / "snapshots" / "snapshot_00002.csv") as f:  # 00001: the fill snapshot at t = 0.75
        rows = list(csv.DictReader(f))
    assert len(rows) == n
    assert np.array_equal(p.id, [int(r["id"]) for r in rows])
    assert np.array_equal(p.position, [[float(r["x"]), float(r["y"])] for r in rows])
    assert np.array_equal(p.diameter, [float(r["diameter"]) for r in rows])
    # the kinetic energy of the arrays is the one timeseries.csv records at t = 2 (8 digits)
    with open(tmp_path / "timeseries.csv") as f:
        row = [r for r in csv.DictReader(f) if abs(float(r["time"]) - 2) < 1e-9][0]
    energy = 0.5 * np.sum(p.mass * np.sum(p.velocity ** 2, axis=1))
    assert energy == pytest.approx(float(row["kinetic_energy_translational"]), rel=1e-7)
    density = hopperdem.particle_density(2)  # mass 1 at diameter 1
    assert np.all(p.mass == pytest.approx(density * np.pi / 4 * p.diameter ** 2))


def test_views_are_zero_copy_read_only_and_keep_their_moment(small_hopper):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    sim.run_until(time=3)
    first, again = sim.particles.position, sim.particles.position
    assert np.shares_memory(first, again)  # the engine's memory, not a copy
    with pytest.raises(ValueError, match="read-only"):
        first[0, 0] = 1.0
    frozen = first.copy()
    sim.step(200)
    assert np.array_equal(first, frozen)  # what it showed when taken, not freed memory
    now = sim.particles.position
    assert not np.shares_memory(first, now)
    assert not np.array_equal(now[: len(frozen)], frozen)  # the bed has moved on
    c = sim.contacts
    assert len(c) > 0 and c.dtype.names[:3] == ("wall", "a", "b")
    pair = c[~c["wall"]]
    ids = set(sim.particles.id.tolist())
    assert set(pair["a"].tolist()) <= ids and set(pair["b"].tolist()) <= ids
    assert np.allclose(np.linalg.norm(c["normal"], axis=1), 1.0)
    assert np.all(c["normal_force"] >= 0)


def test_discharge_and_summary_follow_the_run(small_hopper):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    sim.run_until(time=4)
    assert sim.summary()["status"] == "running" and len(sim.discharge) == 0
    sim.run_until(time=6)
    out = sim.discharge
    assert len(out) == sim.summary()["particles"]["discharged"] > 0
    assert np.all(np.diff(out["time"]) >= 0) and np.all(out["time"] >= 4)
    assert sim.summary()["discharge"]["discharged_mass"] == pytest.approx(out["mass"].sum())
    assert sim.run()["status"] == "finished"
    assert not sim.step(10)  # nothing left to step


def test_a_callback_can_stop_the_stepping(small_hopper):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    assert sim.run(callback=lambda s: s.time < 1.0, every=100)["status"] == "running"
    assert 1.0 <= sim.time < 1.0 + 100 * sim.settings["time"]["step"] + 1e-9
    with pytest.raises(ZeroDivisionError):
        sim.step(10, callback=lambda s: 1 / 0, every=5)
    with pytest.raises(ValueError, match="every"):
        sim.step(10, callback=print, every=0)


def test_checkpoint_and_resume_go_on_bit_for_bit(small_hopper, tmp_path):
    straight = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    straight.run()
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    sim.run_until(time=4.5)
    sim.checkpoint(tmp_path / "at-4.5.bin")
    del sim
    resumed = hopperdem.Simulation.resume(tmp_path / "at-4.5.bin")
    assert resumed.time == pytest.approx(4.5) and resumed.phase == "discharge"
    resumed.run()
    assert np.array_equal(resumed.discharge, straight.discharge)
    assert np.array_equal(resumed.particles.position, straight.particles.position)
    with pytest.raises(hopperdem.CheckpointError, match="holds no resumable run"):
        hopperdem.Simulation.resume(tmp_path)
    (tmp_path / "damaged.bin").write_bytes((tmp_path / "at-4.5.bin").read_bytes()[:-10])
    with pytest.raises(hopperdem.CheckpointError):
        hopperdem.Simulation.resume(tmp_path / "damaged.bin")


def test_the_gil_is_released_while_stepping(small_hopper):
    """Another Python thread runs all along: no gap in it as long as the stepping."""
    # long enough to tell (a fifth of a second), the gate shut all along
    scenario = hopperdem.Scenario.load(small_hopper).update({"time.open": 90, "time.stop": 100, "particles.count": 200})
    sim = hopperdem.Simulation(scenario)
    worker = threading.Thread(target=sim.run_until, kwargs={"time": 40})
    stamps = [time.perf_counter()]
    worker.start()
    while worker.is_alive():
        stamps.append(time.perf_counter())
    worker.join()
    total = stamps[-1] - stamps[0]
    assert sim.time == pytest.approx(40)
    assert total > 0.2, "too short a run to tell"
    assert np.max(np.diff(stamps)) < 0.5 * total


def test_ctrl_c_stops_with_a_checkpoint_and_resumes(small_hopper, tmp_path):
    """SIGINT while stepping: KeyboardInterrupt with a note, the checkpoint written; resumed, the
    run ends with the command line's bytes."""
    run_command_line("run", small_hopper, "--out", tmp_path / "cli", "--no-plot", "--quiet")
    script = tmp_path / "interrupted.py"
    script.write_text(textwrap.dedent(f"""
        import sys, hopperdem
        sim = hopperdem.Simulation(hopperdem.Scenario.load({str(small_hopper)!r}), out={str(tmp_path / "py")!r})
        told = []
        def ready(s):  # Ctrl-C in a callback or in the steps: the same clean stop
            if s.time > 3 and not told:
                told.append(print("ready", flush=True))
        try:
            sim.run(callback=ready, every=50)
        except KeyboardInterrupt as stop:
            print("interrupted", stop.__notes__[0], flush=True)
            sys.exit(130)
        """))
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert child.stdout.readline().strip() == "ready"
    child.send_signal(signal.SIGINT)
    output = child.stdout.read()
    assert child.wait(timeout=60) == 130, output
    assert "interrupted hopperdem: stopped at t = " in output and "hopperdem.Simulation.resume(" in output
    import json
    assert json.loads((tmp_path / "py" / "summary.json").read_text())["status"] == "interrupted"
    sim = hopperdem.Simulation.resume(tmp_path / "py")
    assert sim.out == tmp_path / "py"
    assert sim.run()["status"] == "finished"
    expected, actual = result_files(tmp_path / "cli"), result_files(tmp_path / "py")
    for name in expected:
        assert expected[name] == actual[name], f"{name} differs"


def test_timeseries_is_the_csv_so_far(small_hopper, tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path)
    sim.run()
    series = sim.timeseries
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(series) == len(rows) and series.dtype.names == tuple(rows[0].keys())
    assert np.array_equal(series["time"], [float(r["time"]) for r in rows])
    assert list(series["phase"]) == [r["phase"] for r in rows]
    assert series["particles_inside"][-1] == sim.summary()["particles"]["remaining"]


def test_under_mpirun_it_says_to_use_the_command_line(small_hopper, monkeypatch):
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "2")
    with pytest.raises(hopperdem.InputError, match="runs as one process.*mpirun hopperdem run"):
        hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))


def test_without_out_nothing_is_written(small_hopper, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), checkpoint_seconds=1e-6,
                               checkpoint_interval=0.5)
    assert sim.run()["status"] == "finished"
    assert list(tmp_path.iterdir()) == [small_hopper]


def test_periodic_checkpoints_resume_as_the_command_line(small_hopper, tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path / "py", checkpoint_interval=1)
    sim.run_until(time=5.5)  # the checkpoint at t = 5 is there, as a crash would leave it
    del sim
    resumed = hopperdem.Simulation.resume(tmp_path / "py")
    assert resumed.time == pytest.approx(5.0)
    resumed.run()
    run_command_line("run", small_hopper, "--out", tmp_path / "cli", "--no-plot", "--quiet")
    expected, actual = result_files(tmp_path / "cli"), result_files(tmp_path / "py")
    for name in expected:
        assert expected[name] == actual[name], f"{name} differs"


def test_a_run_folder_goes_on_in_that_folder(small_hopper, tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper), out=tmp_path / "py", checkpoint_interval=1)
    sim.run_until(time=2.5)
    with pytest.raises(hopperdem.InputError, match="goes on in that folder.*resume its checkpoint file"):
        hopperdem.Simulation.resume(tmp_path / "py", out=tmp_path / "elsewhere")
    branch = hopperdem.Simulation.resume(tmp_path / "py" / "checkpoint.bin", out=tmp_path / "elsewhere")
    branch.run()
    sim.run()  # the original, from t = 2.5 on: the branch from t = 2 ends the same
    assert (tmp_path / "elsewhere" / "summary.json").exists()
    assert (tmp_path / "elsewhere" / "discharge.csv").read_bytes() == (tmp_path / "py" / "discharge.csv").read_bytes()


def test_three_dimensions(tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.from_dict({
        "particles.count": 150, "hopper": {"diameter": 8, "orifice": 4, "height": 12},
        "time": {"open": 3, "stop": 6}, "fill.rate": 100}))
    sim.run_until(time=4)
    p, c = sim.particles, sim.contacts
    n = len(p)
    assert sim.dimension == 3 and n > 100
    assert p.position.shape == (n, 3) and p.angular_velocity.shape == (n, 3)
    assert c.dtype["point"].shape == (3,) and len(c) > n
    assert np.all(p.mass == pytest.approx(hopperdem.particle_density(3) * np.pi / 6 * p.diameter ** 3))
    # the ones counted as out but not yet removed are below the outlet (height 0)
    assert p.discharged.any() and np.all(p.position[p.discharged, 2] < 0)
    assert np.all(np.isin(p.id[p.discharged], sim.discharge["id"]))
    assert sim.summary()["dimension"] == 3


def test_another_thread_cannot_look_in_while_it_steps(small_hopper):
    # the gate shut: the run cannot end (the hopper drained) before the looks
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper).update({"time.open": 900, "time.stop": 1000}))
    stop = threading.Event()
    worker = threading.Thread(target=sim.run, kwargs={"callback": lambda s: not stop.is_set(), "every": 500})
    worker.start()
    time.sleep(0.2)  # the worker is in its steps whenever this thread holds the GIL
    try:
        for look in (lambda: sim.particles, lambda: sim.contacts, sim.summary, lambda: sim.step(1)):
            with pytest.raises(RuntimeError, match="stepping in another thread"):
                look()
    finally:
        stop.set()
        worker.join()
    assert len(sim.particles) > 0  # once it has returned


# A small 2D heap: 300 discs poured onto a box's floor from a central feed.
SMALL_HEAP = {
    "simulation.dimension": 2, "particles.count": 300, "particles.polydispersity": 0.2,
    "container.kind": "box", "box.width": 80, "box.height": 20,
    "contact.law": "hertz", "contact.wall_friction": 0.6,
    "time.open": 45, "time.stop": 46, "fill.feed_width": 6, "fill.rate": 10, "fill.thickness": 4,
}


def test_rolling_resistance_steepens_a_heap():
    """contact.rolling from Python: with the spring's rolling resistance the heap stands steeper."""
    angles = {}
    for rolling in ("none", "epsd"):
        # μ_r first: each set is checked at once, and a rolling model with no μ_r is refused
        scenario = hopperdem.Scenario.from_dict(SMALL_HEAP).set("contact.rolling_friction", 0.2)
        scenario.set("contact.wall_rolling_friction", 0.2).set("contact.rolling", rolling)
        summary = hopperdem.Simulation(scenario, out=None).run()
        angles[rolling] = summary["repose"]["angle_mean"]
    assert angles["epsd"] > angles["none"] + 5, angles
    with pytest.raises(hopperdem.InputError, match="resists nothing"):
        hopperdem.Simulation(hopperdem.Scenario.from_dict(SMALL_HEAP).set("contact.rolling", "constant"), out=None)


def test_cohesion_arches_the_wet_hopper_where_the_dry_bed_flows():
    """contact.cohesion from Python: the wet 2D preset's bridges arch over an outlet the dry bed
    flows through; the Bond number is the closed form's; JKR needs the Hertz law."""
    from conftest import SOURCE

    wet = hopperdem.Scenario.load(SOURCE / "examples" / "cohesion" / "wet-hopper-2d.toml").set("time.stop", 35)
    summary = hopperdem.Simulation(wet, out=None).run()
    d = summary["cohesion"]["mean_diameter"]
    closed = 2 * np.pi * (0.5 * d) * 3.2 * np.cos(np.radians(20)) / d**2  # 2πRγ cos θ / (m g), R = 2R* = d/2
    assert summary["cohesion"]["bond_number"] == pytest.approx(closed, rel=1e-12)
    assert summary["arch"]["cohesive"], summary["arch"]
    dry = hopperdem.Simulation(wet.copy().set("contact.cohesion", "none"), out=None).run()
    assert "arch" not in dry and "cohesion" not in dry
    assert dry["particles"]["discharged"] > 10 * summary["particles"]["discharged"]
    with pytest.raises(hopperdem.InputError, match="Hertz"):
        wet.copy().set("contact.cohesion", "jkr")


def test_cohesion_refuses_what_attracts_nothing_or_cannot_be():
    """A cohesion model with nothing to attract by, a bridge with a volume but no tension, a
    wetting angle of 90 degrees or more: each refused with the setting to change."""
    base = {"simulation": {"dimension": 2}, "particles": {"count": 50}}
    cases = [({"contact.cohesion": "liquid_bridge"}, "attracts nothing"),
             ({"contact.law": "hertz", "contact.cohesion": "jkr"}, "attracts nothing"),
             ({"contact.bridge_volume": 0.01, "contact.cohesion": "liquid_bridge"}, "needs both"),
             ({"contact.contact_angle": 90}, "contact.contact_angle")]
    for changes, message in cases:
        scenario = hopperdem.Scenario.from_dict(base)
        with pytest.raises(hopperdem.InputError, match=message):
            for key, value in changes.items():
                scenario.set(key, value)

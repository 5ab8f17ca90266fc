"""Scenarios from Python: the command line's checks and messages, raised as hopperdem.InputError."""
import os

import numpy as np
import pytest

import hopperdem
from conftest import SMALL_HOPPER


def test_load_resolves_every_setting(small_hopper):
    s = hopperdem.Scenario.load(small_hopper)
    assert s.dimension == 2
    assert s["hopper.orifice"] == 6.0
    assert s["particles.count"] == 60
    assert s.settings["hopper"]["diameter"] == 10.0
    assert "[hopper]" in s.toml and s.source == str(small_hopper)


def test_a_dict_is_the_same_scenario_as_its_file(small_hopper):
    nested = hopperdem.Scenario.from_dict({
        "simulation": {"dimension": 2}, "particles": {"count": 60},
        "hopper": {"diameter": 10, "orifice": 6, "height": 20}, "time": {"open": 4, "stop": 9},
        "fill": {"rate": 40}, "output": {"snapshot_interval": 2, "snapshot_csv": True}})
    dotted = hopperdem.Scenario.from_dict({
        "simulation.dimension": 2, "particles.count": 60, "hopper.diameter": 10, "hopper.orifice": 6,
        "hopper.height": 20, "time": {"open": 4}, "time.stop": 9, "fill.rate": 40, "output.snapshot_interval": 2,
        "output.snapshot_csv": True})
    from_file = hopperdem.Scenario.load(small_hopper)
    assert nested.toml == from_file.toml == dotted.toml
    assert hopperdem.Scenario.from_toml(SMALL_HOPPER).toml == from_file.toml


def test_set_overrides_as_the_command_line_does(small_hopper):
    s = hopperdem.Scenario.load(small_hopper)
    assert s.set("hopper.orifice", 5).set("contact.law", "hertz") is s
    assert s["hopper.orifice"] == 5.0 and s["contact.law"] == "hertz"
    assert s.overrides == ["hopper.orifice=5", "contact.law='hertz'"]
    s.set("hopper.orifice", np.float64(4.5))  # numpy numbers are numbers
    s.set("particles.count", np.int64(50))
    assert s["hopper.orifice"] == 4.5 and s["particles.count"] == 50


def test_copies_are_independent(small_hopper):
    base = hopperdem.Scenario.load(small_hopper)
    other = base.copy().set("hopper.orifice", 4)
    assert base["hopper.orifice"] == 6.0 and other["hopper.orifice"] == 4.0


def test_a_refused_set_names_the_call_and_changes_nothing(small_hopper):
    s = hopperdem.Scenario.load(small_hopper)
    with pytest.raises(hopperdem.InputError) as error:
        s.set("hopper.orifice", -3)
    message = str(error.value)
    assert message.startswith("Scenario.set('hopper.orifice', -3): setting 'hopper.orifice' = -3 is not allowed")
    assert "allowed: a number > 0" in message
    assert s["hopper.orifice"] == 6.0 and s.overrides == []
    # a value that breaks a rule between settings: the same message as the command line's
    with pytest.raises(hopperdem.InputError, match="hopper.orifice = 12 must be smaller than hopper.diameter = 10"):
        s.set("hopper.orifice", 12)
    with pytest.raises(hopperdem.InputError, match="unknown setting 'hopper.orifce'; did you mean 'hopper.orifice'"):
        s.set("hopper.orifce", 3)
    with pytest.raises(hopperdem.InputError, match="expected a number"):
        s.set("hopper.orifice", "wide")
    assert isinstance(hopperdem.InputError("x"), ValueError)


def test_update_checks_the_settings_together_in_any_order(small_hopper):
    # one at a time, the narrower hopper is refused before the smaller orifice arrives
    with pytest.raises(hopperdem.InputError, match="hopper.orifice = 6 must be smaller than hopper.diameter = 5"):
        hopperdem.Scenario.load(small_hopper).set("hopper.diameter", 5)
    changes = [{"hopper.diameter": 5, "hopper.orifice": 3}, {"hopper.orifice": 3, "hopper.diameter": 5},
               {"hopper": {"diameter": 5, "orifice": 3}}]
    scenarios = [hopperdem.Scenario.load(small_hopper).update(change) for change in changes]
    for s in scenarios:
        assert s["hopper.diameter"] == 5.0 and s["hopper.orifice"] == 3.0
        assert s.settings == scenarios[0].settings
    # the command line accepts the same two --set arguments, with the same settings
    assert scenarios[0].settings["hopper"] == hopperdem.Scenario.load(small_hopper).set(
        "hopper.orifice", 3).set("hopper.diameter", 5).settings["hopper"]


def test_a_refused_update_changes_nothing(small_hopper):
    s = hopperdem.Scenario.load(small_hopper).set("particles.count", 50)
    before = (s.toml, list(s.overrides))
    with pytest.raises(hopperdem.InputError, match="hopper.orifice = 8 must be smaller than hopper.diameter = 7"):
        s.update({"hopper.orifice": 8, "hopper.diameter": 7})
    # a cross-check the change fails names the change, not the scenario's file (issue 41)
    with pytest.raises(hopperdem.InputError, match=r"^Scenario.update\(\{'hopper.orifice': 25\}\) refused: "
                                                   r"hopper.orifice = 25 must be smaller"):
        s.update({"hopper.orifice": 25})
    with pytest.raises(hopperdem.InputError, match=r"^Scenario.set\('hopper.orifice', 25\) refused: "):
        s.copy().set("hopper.orifice", 25)
    with pytest.raises(hopperdem.InputError, match=r"Scenario.update\(\{'hopper.orifice': -3\}\)"):
        s.update({"hopper.diameter": 12, "hopper.orifice": -3})
    with pytest.raises(hopperdem.InputError, match="key 1 under 'hopper' is a int, not a string"):
        s.update({"hopper": {1: 2}})
    with pytest.raises(hopperdem.InputError, match="unknown setting 'hopper.orifce'"):
        s.update({"hopper.orifce": 3})
    assert (s.toml, list(s.overrides)) == before and s["particles.count"] == 50


def test_dict_errors_name_the_key_value_and_what_is_allowed():
    with pytest.raises(hopperdem.InputError, match=r"Scenario.from_dict: setting 'contact.law' = 'spring' is not "
                                                   r"allowed: not a known choice \(allowed: one of: "):
        hopperdem.Scenario.from_dict({"contact": {"law": "spring"}})
    with pytest.raises(hopperdem.InputError, match="unknown table \\[hoper\\]; did you mean \\[hopper\\]"):
        hopperdem.Scenario.from_dict({"hoper": {"orifice": 3}})
    with pytest.raises(hopperdem.InputError, match="setting 'hopper.orifice' = None is not allowed: a NoneType"):
        hopperdem.Scenario.from_dict({"hopper": {"orifice": None}})


def test_a_file_that_is_not_there_or_not_toml(tmp_path):
    with pytest.raises(hopperdem.InputError, match="cannot read scenario file '.*missing.toml': no such file"):
        hopperdem.Scenario.load(tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("[hopper]\norifice = = 3\n")
    with pytest.raises(hopperdem.InputError, match="broken.toml:2:.*not valid TOML"):
        hopperdem.Scenario.load(broken)
    with pytest.raises(KeyError, match="no setting 'hopper.width'"):
        hopperdem.Scenario.from_dict({})["hopper.width"]


def test_a_mesh_scenario_read_by_tomllib_is_the_files(tmp_path):
    """Lists of dicts are arrays of tables ([[mesh.surfaces]]); relative STL paths are taken
    from base_directory."""
    import tomllib
    from conftest import SOURCE
    path = SOURCE / "examples" / "mesh" / "paper-3d-mf-stl.toml"
    settings = tomllib.loads(path.read_text())
    assert hopperdem.Scenario.from_dict(settings, base_directory=path.parent).toml == hopperdem.Scenario.load(path).toml
    with pytest.raises(hopperdem.InputError, match="cannot read STL file '.*paper-3d-mf/walls.stl'"):
        hopperdem.Scenario.from_dict(settings, base_directory=tmp_path)


def test_import_from_another_checkout_says_whose_build_it_is(tmp_path):
    """`import hopperdem` inside another checkout than the one built says so (issue 41)."""
    import subprocess
    import sys
    other = tmp_path / "other-checkout"
    (other / "scripts").mkdir(parents=True)
    (other / "scripts" / "setup.sh").write_text("")
    (other / "src" / "hopperdem").mkdir(parents=True)
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    env.pop("HOPPERDEM_QUIET_IMPORT", None)
    elsewhere = subprocess.run([sys.executable, "-c", "import hopperdem"], cwd=other, env=env, capture_output=True, text=True)
    assert "not of the checkout you are in" in elsewhere.stderr, elsewhere.stderr
    at_home = subprocess.run([sys.executable, "-c", "import hopperdem"], cwd=hopperdem.__source_dir__, env=env,
                             capture_output=True, text=True)
    assert "not of the checkout" not in at_home.stderr, at_home.stderr

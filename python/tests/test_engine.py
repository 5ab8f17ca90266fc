"""hopperdem.Engine: particles by hand, every refusal of add_particles, the contact against its
analytic law, prescribed motion and external forces, and checkpoint and load bit for bit."""
import math

import numpy as np
import pytest

import hopperdem

BOX = {"simulation.dimension": 3, "container.kind": "box", "box.width": 6, "box.depth": 6, "box.height": 10}


def box_engine(**settings):
    return hopperdem.Engine(hopperdem.Scenario.from_dict({**BOX, **settings}))


# Each refusal: the arguments, and what its message must say.
REFUSALS = {
    "position not finite": (dict(position=[[0, 0, math.nan]]), "position (0, 0, nan) is not finite"),
    "velocity not finite": (dict(position=[[0, 0, 5]], velocity=[[0, math.inf, 0]]), "velocity (0, inf, 0) is not finite"),
    "angular velocity not finite": (dict(position=[[0, 0, 5]], angular_velocity=[[math.nan, 0, 0]]),
                                    "angular_velocity (nan, 0, 0) is not finite"),
    "diameter not finite": (dict(position=[[0, 0, 5]], diameter=math.nan), "diameter (nan) is not finite"),
    "diameter below the sizes": (dict(position=[[0, 0, 5]], diameter=0.5), "diameter 0.5 is outside [0.9, 1]"),
    "diameter above the unit": (dict(position=[[0, 0, 5]], diameter=1.5), "diameter 1.5 is outside [0.9, 1]"),
    "species not whole": (dict(position=[[0, 0, 5]], species=1.5), "species 1.5 is not allowed"),
    "species negative": (dict(position=[[0, 0, 5]], species=-1), "species -1 is not allowed"),
    "fixed not a flag": (dict(position=[[0, 0, 5]], fixed=2), "fixed = 2 is not True or False"),
    "faster than the time step allows": (dict(position=[[0, 0, 5]], velocity=[0, 0, -50]),
                                         "faster than the fastest impact this scenario's time step is checked for"),
    "outside the walls": (dict(position=[[3.6, 0, 5]]), "lies outside the container"),
    "below the floor": (dict(position=[[0, 0, -0.5]]), "lies outside the container"),
    "overlapping a wall": (dict(position=[[0, 0, 0.4]]), "overlaps the wall 'floor' by 0.1 of its diameter"),
    "overlapping a held particle": (dict(position=[[0.9, 0, 2]]), "overlaps the particle of id 0 by 0.1"),
    "overlapping another new one": (dict(position=[[-2, 0, 5], [-2, 0, 5.95]]), "particle 1 at (-2, 0, 5.95) overlaps "
                                                                              "particle 0 by 0.05"),
    "wrong number of components": (dict(position=[[0, 0]]), "position has shape (1, 2); it takes (n, 3)"),
    "rows that do not match": (dict(position=[[0, 0, 5], [2, 0, 5]], diameter=[1, 1, 1]),
                               "diameter has 3 rows for 2 particles"),
    "not numbers": (dict(position="here"), "position = 'here' is not an array of numbers"),
    "max_overlap out of range": (dict(position=[[0, 0, 5]], max_overlap=1.5), "max_overlap = 1.5 is not allowed"),
}


@pytest.mark.parametrize("case", REFUSALS.keys())
def test_add_particles_refuses_what_the_command_line_refuses(case):
    engine = box_engine()
    engine.add_particles([[0, 0, 2]])  # the held particle of "overlapping a held particle"
    arguments, message = REFUSALS[case]
    with pytest.raises(hopperdem.InputError, match=None) as refused:
        engine.add_particles(**arguments)
    assert message in str(refused.value)
    assert len(engine) == 1  # nothing added


def test_a_species_the_mixture_has_not_is_refused():
    engine = hopperdem.Engine(hopperdem.Scenario.from_dict(
        {**BOX, "particles.distribution": "discrete", "particles.sizes": [1.0, 0.95], "particles.fractions": [0.5, 0.5]}))
    engine.add_particles([[0, 0, 2]], 0.95, species=1)
    with pytest.raises(hopperdem.InputError, match="species 2 is not allowed .* one of the mixture's"):
        engine.add_particles([[2, 0, 2]], species=2)


def test_ids_are_kept_through_removal_and_rows_find_them():
    engine = box_engine()
    ids = engine.add_particles([[x, 0, 2] for x in (-2, 0, 2)])
    assert list(ids) == [0, 1, 2]
    engine.remove_particles([1])
    assert sorted(engine.ids) == [0, 2]
    assert engine.positions[engine.rows([2])[0]][0] == 2
    assert list(engine.add_particles([[0, 0, 4]])) == [3]  # ids are never reused
    with pytest.raises(hopperdem.InputError, match="no particle has id 1"):
        engine.remove_particles([1])


@pytest.mark.parametrize("law,force", [
    ("hertz", lambda overlap: 4 / 3 * 50000 * math.sqrt(0.25) * overlap ** 1.5),  # SPEC eq. 1, R* = 1/4
    ("hooke", lambda overlap: 500 * overlap),                                     # eq. 3
])
def test_a_hand_placed_pair_has_the_analytic_contact_force(law, force):
    """No gravity and no damping: the elastic force at the separation the step left, equal and opposite."""
    engine = box_engine(**{"simulation.gravity": [0, 0, 0], "contact.law": law, "contact.normal_damping": 0,
                           "contact.tangential_damping": 0})
    a, b = engine.add_particles([[0, 0, 3], [0.99, 0, 3]], max_overlap=0.02)
    engine.record_contacts = True
    engine.step(1)
    rows = engine.rows([a, b])
    x = engine.positions[rows]
    separation = np.linalg.norm(x[1] - x[0])
    expected = force(1.0 - separation)
    contact = engine.contacts[~engine.contacts["wall"]]
    assert len(contact) == 1
    assert contact["normal_force"][0] == pytest.approx(expected, rel=1e-12)
    f = engine.forces[rows]
    assert f[0][0] == pytest.approx(-expected, rel=1e-12)
    assert np.array_equal(f[0], -f[1])
    assert np.all(f[:, 1:] == 0)


def test_a_fixed_particle_moves_at_its_velocity_whatever_pushes_it():
    engine = box_engine()
    engine.add_particles([[x, 0, 0.5] for x in (-1, 0, 1)])
    probe = engine.add_particles([[0, 0, 2.5]], velocity=[0, 0, -0.5], fixed=True)[0]
    steps = 2100  # at the step of 0.001, down 1.05 to z = 1.45: into the middle ball, held by the floor
    engine.step(steps)
    row = engine.rows([probe])[0]
    assert engine.positions[row][2] == pytest.approx(2.5 - 0.5 * steps * engine.time_step, abs=1e-12)
    assert np.array_equal(engine.velocities[row], [0, 0, -0.5])
    assert engine.forces[row][2] > 2  # the bed pushes back (beyond its weight of 1), and the probe goes on
    engine.set_velocities([probe], velocity=[0, 0, 0])
    engine.step(10)
    assert engine.positions[engine.rows([probe])[0]][2] == pytest.approx(1.45, abs=1e-9)


def test_an_external_force_is_added_to_gravity():
    engine = box_engine()
    ball = engine.add_particles([[0, 0, 5]])[0]
    engine.set_external_forces([ball], [[0, 0, 1.0]])  # its weight, upwards: it floats
    engine.step(100)
    assert engine.positions[0][2] == 5
    assert np.array_equal(engine.forces[0], [0, 0, 0])
    engine.set_external_forces([ball], [[0, 0, 0]])
    engine.step(100)
    assert engine.positions[0][2] < 5


def test_a_wall_moved_from_python_pushes_and_its_force_is_measured():
    engine = box_engine(**{"simulation.gravity": [1, 0, 0]})  # the ball rests on wall_x_high
    engine.add_particles([[2.5, 0, 3]])
    engine.step(4000)
    assert engine.wall_forces()["wall_x_high"][0] == pytest.approx(1.0, rel=1e-6)  # its weight along +x
    engine.move_wall("wall_x_high", [-0.5, 0, 0])
    engine.step(1000)  # a time unit: the wall moved 0.5 in and took the ball with it
    assert engine.positions[0][0] == pytest.approx(2.0, abs=2e-3)
    with pytest.raises(hopperdem.InputError, match="this container has not"):
        engine.move_wall("lid", [0, 0, 1])


def engine_with_everything():
    """A bed, a fixed probe moving into it, an external force and a moving wall, on two threads."""
    engine = hopperdem.Engine(hopperdem.Scenario.from_dict({**BOX, "box.width": 4, "box.depth": 4}), threads=2)
    rng = np.random.default_rng(7)
    lattice = np.array([[x, y, z] for x in (-1.2, 0, 1.2) for y in (-1.2, 0, 1.2) for z in (0.6, 1.8, 3.0)])
    ids = engine.add_particles(lattice + rng.uniform(-0.05, 0.05, lattice.shape), rng.uniform(0.9, 1.0, len(lattice)))
    probe = engine.add_particles([[0.3, 0.3, 6]], velocity=[0, 0, -1], fixed=True)[0]
    engine.set_external_forces(ids[:3], [[0.2, 0, 0]] * 3)
    engine.move_wall("wall_y_low", [0, 0.1, 0])
    return engine, probe


def state(engine):
    return b"".join(a.tobytes() for a in (engine.ids, engine.positions, engine.velocities, engine.angular_velocities,
                                          engine.forces, engine.torques)) + repr(engine.time).encode()


def test_checkpoint_and_load_go_on_bit_for_bit(tmp_path):
    straight, _ = engine_with_everything()
    straight.step(3000)

    resumed, probe = engine_with_everything()
    resumed.step(1500)
    resumed.checkpoint(tmp_path / "engine.bin")
    loaded = hopperdem.Engine.load(tmp_path / "engine.bin", threads=1)  # the others ran on two
    loaded.step(1500)
    assert state(loaded) == state(straight)
    assert loaded.step_count == 3000

    # what the first half set from Python carries over: the probe keeps moving, the force pushing
    assert loaded.velocities[loaded.rows([probe])[0]][2] == -1


def test_a_run_checkpoint_is_not_an_engine_checkpoint(small_hopper, tmp_path):
    sim = hopperdem.Simulation(hopperdem.Scenario.load(small_hopper))
    sim.step(10)
    sim.checkpoint(tmp_path / "run.bin")
    with pytest.raises(hopperdem.CheckpointError, match="is a run's checkpoint, not an engine's"):
        hopperdem.Engine.load(tmp_path / "run.bin")


def test_the_time_step_is_the_scenarios_checked_one():
    with pytest.raises(hopperdem.InputError, match="time.step"):
        hopperdem.Engine(hopperdem.Scenario.from_dict({**BOX, "time.step": 0.5}))
    engine = box_engine()
    assert engine.time_step == hopperdem.Scenario.from_dict(BOX)["time.step"]


def test_views_show_the_moment_they_were_taken():
    engine = box_engine()
    engine.add_particles([[0, 0, 5]])
    before = engine.positions
    engine.step(100)
    assert before[0][2] == 5 and engine.positions[0][2] < 5
    with pytest.raises(ValueError):
        before[0][2] = 1  # read-only


def test_an_engine_checkpoint_is_not_a_run_checkpoint(tmp_path):
    engine = box_engine()
    engine.add_particles([[0, 0, 5]])
    engine.checkpoint(tmp_path / "engine.bin")
    with pytest.raises(hopperdem.CheckpointError, match="is a checkpoint of Python's hopperdem.Engine, not of a run"):
        hopperdem.Simulation.resume(tmp_path / "engine.bin")


def test_another_thread_may_not_look_in_while_it_steps():
    import threading
    engine = box_engine()
    engine.add_particles([[0, 0, 5]])
    stepping = threading.Thread(target=engine.step, args=(20_000,))
    stepping.start()
    refused = 0
    while stepping.is_alive() and refused == 0:
        try:
            engine.positions
        except RuntimeError as error:
            assert "stepping in another thread" in str(error)
            refused += 1
    stepping.join()
    assert refused == 1
    assert engine.step_count == 20_000

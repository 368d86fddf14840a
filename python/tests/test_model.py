"""Piles, states and systems: arrays as views, forces and energies from the force engine."""
import math

import numpy as np
import pytest

import grainpile
from conftest import SMALL


@pytest.fixture(scope="module")
def cfg():
    return grainpile.Config(**SMALL)


def test_pile_arrays_are_read_only_views(cfg):
    pile = grainpile.build_pile(cfg)
    assert pile.grain_count == 74
    for a in (pile.radii, pile.masses, pile.positions, pile.velocities, pile.base_x):
        assert not a.flags.writeable
        assert a.base is not None  # a view, not a copy
        with pytest.raises(ValueError):
            a[0] = 1.0
    assert pile.positions.shape == (74, 2) and pile.velocities.shape == (74, 2)
    assert np.all(pile.radii == cfg["grain.radius"])
    state = pile.initial_state()
    assert np.array_equal(state.positions, pile.positions)
    state.positions[0, 0] += 1e-3  # a copy: the pile does not change
    assert state.positions[0, 0] != pile.positions[0, 0]
    assert np.all(pile.positions[:, 0] > 0) and np.all(pile.positions[:, 0] < pile.box_width)
    assert sorted(set(pile.layers.tolist())) == [0, 1, 2, 3]


def test_state_views_write_through():
    s = grainpile.State(3)
    s.positions[:, 0] = [1.0, 2.0, 3.0]
    s.velocities[2, 1] = -4.0
    # the State layout: x | y | vx | vy
    assert s.values.tolist() == [1, 2, 3, 0, 0, 0, 0, 0, 0, 0, 0, -4.0]


def free_grains(cfg, theta_deg):
    """Three grains high above the base and away from the walls: gravity alone acts on them."""
    r, m = cfg["grain.radius"], cfg["grain.mass"]
    pos = np.array([[0.02, 0.05], [0.03, 0.06], [0.04, 0.05]])  # [m], sigma = 2 mm
    vel = np.array([[0.0, 0.0], [0.1, -0.2], [0.0, 0.3]])
    pile = grainpile.make_pile(cfg, 0.06, pos, vel, [r] * 3, [m] * 3)
    system = grainpile.System(cfg, pile)
    assert system.drag_rate == cfg["model.settling_drag_rate"]  # a System starts as settling does
    system.drag_rate = 0.0
    system.tilt_deg = theta_deg
    return system, grainpile.State.from_arrays(pos, vel)


def test_gravity_alone_on_free_grains(cfg):
    system, state = free_grains(cfg, 20.0)
    g = cfg["model.gravity"]
    gx, gy = system.gravity
    assert gx == pytest.approx(g * math.sin(math.radians(20.0)), rel=1e-15)
    assert gy == pytest.approx(-g * math.cos(math.radians(20.0)), rel=1e-15)
    acc = system.accelerations(state)
    assert np.all(acc == [gx, gy])
    assert np.allclose(system.forces(state), system.masses[:, None] * [gx, gy], rtol=1e-15, atol=0)
    system.drag_rate = 50.0  # the settling drag: a = g - b v
    assert np.allclose(system.accelerations(state), [gx, gy] - 50.0 * state.velocities, rtol=1e-14, atol=1e-14)
    system.drag_rate = 0.0
    e = system.energies(state)
    m = system.masses
    assert e["kinetic"] == pytest.approx(0.5 * np.sum(m * np.sum(state.velocities ** 2, axis=1)), rel=1e-14)
    assert e["potential"] == pytest.approx(-np.sum(m * (gx * state.positions[:, 0] + gy * state.positions[:, 1])), rel=1e-12)


def test_pair_force_is_minus_the_energy_gradient(cfg):
    """Two grains pressed together, a third free (model A, at rest: no dashpot): F = -dU/dx."""
    r, m = cfg["grain.radius"], cfg["grain.mass"]
    pos = np.array([[0.02, 0.05], [0.02 + 2 * r * 0.995, 0.05], [0.04, 0.05]])
    pile = grainpile.make_pile(cfg, 0.06, pos, np.zeros((3, 2)), [r] * 3, [m] * 3, max_overlap=0.05)
    system = grainpile.System(cfg, pile)
    system.tilt = 0.0
    state = grainpile.State.from_arrays(pos, np.zeros((3, 2)))
    f = system.forces(state)
    assert f[0, 0] < 0 < f[1, 0]  # repulsive
    h = 1e-9
    plus, minus = state.copy(), state.copy()
    plus.positions[1, 0] += h
    minus.positions[1, 0] -= h
    grad = (system.potential_energy(plus) - system.potential_energy(minus)) / (2 * h)
    assert f[1, 0] == pytest.approx(-grad, rel=1e-5)


def test_a_state_of_another_pile_is_refused(cfg):
    system = grainpile.System(cfg)
    with pytest.raises(grainpile.ConfigError, match="3 grains"):
        system.accelerations(grainpile.State(3))

"""The integrators over a system: advance(t), work counters, the ARKODE tables."""
import numpy as np
import pytest

import grainpile
from conftest import SMALL
from test_model import free_grains


@pytest.fixture(scope="module")
def cfg():
    return grainpile.Config(**SMALL)


def test_verlet_free_fall_is_exact_and_counts_its_work(cfg):
    system, state = free_grains(cfg, 10.0)
    x0, v0 = state.positions.copy(), state.velocities.copy()
    verlet = grainpile.verlet(system, state, dt=1e-4)
    r = verlet.advance(0.01)
    assert r["reason"] == "end"
    assert state.time == 0.01
    assert verlet.stats["steps"] == 100 and verlet.stats["rhs_evaluations"] == 101
    assert r["work"] == verlet.stats
    g = np.array(system.gravity)
    t = 0.01
    assert np.allclose(state.positions, x0 + v0 * t + 0.5 * g * t * t, rtol=1e-12, atol=1e-15)
    assert np.allclose(state.velocities, v0 + g * t, rtol=1e-12, atol=1e-15)
    assert verlet.describe().startswith("verlet") and verlet.order == 2


def test_arkode_tables_by_name(cfg):
    tables = grainpile.arkode_tables()
    assert "ARKODE_DORMAND_PRINCE_7_4_5" in tables and "ARKODE_VERNER_8_5_6" in tables
    system, state = free_grains(cfg, 10.0)
    assert grainpile.arkode(system, state, table="VERNER_8_5_6").order == 6
    assert grainpile.arkode(system, state, table="ARKODE_BOGACKI_SHAMPINE_4_2_3").order == 3
    with pytest.raises(grainpile.ConfigError, match="DORMAND_PRINCE_7_4_5"):
        grainpile.arkode(system, state, table="NO_SUCH_TABLE")


def test_arkode_on_the_pile_conserves_what_it_should(cfg):
    """Settling pile (model A with eta: dissipative): ARKODE's energy never rises by more than
    its tolerance allows; the counters add up."""
    system = grainpile.System(cfg)
    system.tilt_deg = 0.0
    state = system.pile.initial_state()
    e0 = system.energies(state)["total"]
    ark = grainpile.arkode(system, state, rtol=1e-8)
    ark.advance(0.002)
    s = ark.stats
    assert s["steps"] > 0 and s["rhs_evaluations"] >= 6 * s["steps"]
    assert system.energies(state)["total"] <= e0 + 1e-7 * abs(e0)


def test_integrator_from_config_is_the_runs(cfg):
    system = grainpile.System(cfg)
    state = system.pile.initial_state()
    it = grainpile.integrator(cfg, system, state)
    assert it.describe() == grainpile.verlet(system, state, dt=5e-7).describe()
    with pytest.raises(grainpile.ConfigError, match="integrator.dt"):  # Verlet's step only
        grainpile.Config(**{"integrator.method": "arkode", "integrator.dt": 1e-6})


def test_two_integrators_have_their_own_engines(cfg):
    """The same start advanced twice, interleaved with another state: bitwise the same."""
    system = grainpile.System(cfg)
    system.tilt_deg = 26.0
    a, b = system.pile.initial_state(), system.pile.initial_state()
    other = system.pile.initial_state()
    other.positions[:, 0] += 1e-5
    ia, ib, io = (grainpile.verlet(system, s, dt=5e-7) for s in (a, b, other))
    ia.advance(0.001)
    io.advance(0.001)
    ib.advance(0.001)
    assert np.array_equal(a.values, b.values)


def test_a_blow_up_is_a_numerical_error(cfg):
    """Far too long a step drives grains into each other's cores: NumericalError, with the
    library's message, the time and the grain."""
    system = grainpile.System(cfg)
    system.drag_rate = 0.0
    state = system.pile.initial_state()
    with pytest.raises(grainpile.NumericalError) as e:
        grainpile.verlet(system, state, dt=2e-4).advance(0.05)
    assert "try a smaller integrator.dt" in str(e.value)
    assert 0 < e.value.time <= 0.05 and isinstance(e.value, grainpile.Error)
    assert e.value.grain is None or 0 <= e.value.grain < system.grain_count


def test_model_c_through_the_module_spins_a_disk_down_to_rolling():
    """Model C from a configuration: a disk spun at omega_0 on the flat floor of a cosine base
    of zero amplitude ends rolling at v = -omega_0 r / 3 (the lever arm r - delta makes it
    0.04 % more)."""
    cfg = grainpile.Config(**{**SMALL, "model.type": "C", "model.friction": 0.3, "base.type": "cosine",
                              "base.amplitude": 0.0})
    r, m = cfg["grain.radius"], cfg["grain.mass"]
    floor = 0.5 * np.sqrt(3.0) * 2 * r - r
    delta = 0.5 * (m * cfg["model.gravity"] / cfg["model.normal_stiffness"]) ** (2.0 / 3.0)
    pos = np.array([[0.03 + r, floor + r - delta]])
    pile = grainpile.make_pile(cfg, 0.06, pos, np.zeros((1, 2)), [r], [m])
    system = grainpile.System(cfg, pile)
    system.drag_rate = 0.0
    assert system.model == "C"
    bare = grainpile.State.from_arrays(pos, np.zeros((1, 2)))
    with pytest.raises(grainpile.ConfigError, match="model_state"):
        system.kinetic_energy(bare)
    state = system.model_state(bare)
    omega0 = 50.0
    state.aux[1] = omega0  # the layout: angles (N), spins (N), the slots
    verlet = grainpile.verlet(system, state, dt=1e-6)
    verlet.advance(0.04)
    v = state.velocities[0, 0]
    assert abs(v + omega0 * r / 3) < 3e-3 * omega0 * r / 3
    assert abs(system.spins(state)[0] * (r - delta) + v) < 1e-3 * abs(v)  # rolling

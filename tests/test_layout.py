"""The state's named layout, the method codes, the drivers' registry, and the force terms'
wrench on a debris body (kernels/layout.py, kernels/steppers/drive.py, drivers/,
kernels/contact.py)."""

import numpy as np
import pytest

import tethernet
from tethernet.drivers import DRIVERS, driver
from tethernet.drivers.buffers import model_switches, new_memory_and_work, new_stepper
from tethernet.kernels import layout
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import drive
from tethernet.kernels.steppers.common import Samples
from tethernet.model.outputs import ENERGY_TERMS
from tethernet.model.system import assemble


def test_state_blocks_follow_one_another():
    """Positions, velocities, bristles (3 per contact slot), energies, then the (empty) body
    blocks: the offsets the kernels use are those of the assembled state."""
    model = assemble(tethernet.load_scenario("capture"))
    n, s = model.node_count, model.system.slots_per_node
    assert layout.velocity_offset.py_func(n) == 3 * n
    assert layout.bristle_offset.py_func(n) == 6 * n
    assert layout.energy_offset.py_func(n, s) == 6 * n + 3 * n * s
    assert layout.body_offset.py_func(n, s) == layout.energy_offset.py_func(n, s) + 4
    assert len(model.y0) == layout.state_size(n, s) == layout.body_offset.py_func(n, s)
    assert layout.state_size(n, s, 2) == len(model.y0) + 2 * layout.BODY_BLOCK
    # slot k of node i on debris d's face f
    assert layout.slot_index.py_func(5, s, 0, s - 1) == 5 * s + s - 1


def test_sample_energy_columns_are_the_catalogue():
    """The samples' energy columns: kinetic and the two elastic energies, then the state's
    four accumulators, as the output catalogue lists them."""
    names = list(ENERGY_TERMS)
    assert layout.SAMPLE_ENERGY_COUNT == len(names) == 7
    assert names[layout.SAMPLE_KINETIC] == "kinetic"
    assert names[layout.SAMPLE_ACCUMULATED + layout.ENERGY_BRISTLE_RESET] == "bristle reset work"
    assert "count" == Samples._fields[0]


@pytest.mark.parametrize("method, expected", [
    ("dopri5", (None, None, None, None, None)),
    ("dopri5-rkc", (None, True, None, None, None)),
    ("semi-implicit", (True, True, None, None, None)),
    ("imex", (None, True, None, None, None)),
])
def test_method_codes_map_to_their_switches(method, expected):
    assert drive.switches(drive.METHODS[method], False) == expected
    assert drive.switches(drive.METHODS[method], True)[2] is True
    assert drive.switches(drive.METHODS[method], False, True) == (*expected[:3], True, None)
    assert drive.switches(drive.METHODS[method], False, True, True) == (*expected[:3], True, True)
    with pytest.raises(ValueError, match="shaped implies extended"):
        drive.switches(drive.METHODS[method], False, False, True)


def test_unknown_method_code_is_refused():
    with pytest.raises(ValueError, match="unknown method code 7"):
        drive.switches(7, False)
    with pytest.raises(ValueError, match="unknown method code 7"):
        drive.implicit_switch(7)


def test_only_imex_takes_the_implicit_stepper():
    assert [drive.implicit_switch(code) for code in sorted(drive.METHODS.values())] == \
        [None, None, None, True]


def test_every_method_has_a_driver():
    """One driver per integrator.method the scenario allows."""
    from typing import get_args, get_type_hints

    from tethernet.model.scenario import IntegratorConfig

    methods = get_args(get_type_hints(IntegratorConfig)["method"])
    assert set(DRIVERS) == set(methods)
    assert driver("scipy").__name__ == "run_scipy"
    assert driver("dopri5") is driver("semi-implicit")
    with pytest.raises(ValueError, match="integrator.method = 'rk4': one of dopri5"):
        driver("rk4")


def test_settings_are_the_scenarios():
    model = assemble(tethernet.load_scenario(
        "capture", {"integrator.method": "semi-implicit",
                    "integrator.semi_implicit.time_step": 5e-5}))
    st = new_stepper(model)
    assert st.settings.time_step == 5e-5
    assert st.settings.contact_resolution == model.scenario.integrator.contact_resolution
    assert st.counters.shape == (layout.COUNTER_COUNT,)


def _pressed_on_the_cylinder(height: float, depth: float):
    """The paper's capture with node 8 (an inner node) pressed ``depth`` into the cylinder's
    lateral face at ``height`` above its centre, at rest; the other nodes far away."""
    model = assemble(tethernet.load_scenario("capture", {"contact.friction": "none"}))
    system = model.system
    i = 7
    c = system.debris_center[0]
    rc = system.debris_size[0, 0]
    y = model.y0.copy()
    n = model.node_count
    y[3 * n: 6 * n] = 0.0
    y[3 * i: 3 * i + 3] = c + np.array([rc + system.node_radius[i] - depth, 0.0, height])
    mem, work = new_memory_and_work(model)
    assert drive.evaluate(0.0, y, np.zeros_like(y), *map(reference, (system, mem, work)),
                          *model_switches(model)[1:])
    return model, i, work


def test_wrench_on_the_body_by_hand():
    """A node at rest pressed 1e-5 m into the lateral face at x = R_c + R_i - delta, 0.5 m
    above the centre: on the node the Hertz force kbar delta^1.5 along +x; on the cylinder its
    opposite at the contact point q = c + (R_c, 0, 0.5), so the torque about the centre is
    (R_c, 0, 0.5) x (-F, 0, 0) = (0, -0.5 F, 0)."""
    depth, height = 1e-5, 0.5
    model, i, work = _pressed_on_the_cylinder(height, depth)
    kbar = model.system.slot_kbar[i, 0]
    f = kbar * depth ** 1.5
    np.testing.assert_allclose(work.body_force[0], [-f, 0.0, 0.0], rtol=1e-9, atol=1e-12 * f)
    np.testing.assert_allclose(work.body_torque[0], [0.0, -height * f, 0.0], rtol=1e-6,
                               atol=1e-9 * f)


def test_body_force_balances_the_contacts(capture_short_bristle_run):
    """Action and reaction: the debris' force is minus the sum of the nodes' contact forces
    (normal and friction), so the nodes' and the body's momenta change by opposite amounts.
    Checked at the samples of the capture's first impact, with friction."""
    capture = capture_short_bristle_run
    model = assemble(capture.scenario)
    mem, work = new_memory_and_work(model)
    refs = tuple(map(reference, (model.system, mem, work)))
    positions = capture.node_position
    velocities = capture.node_velocity
    times = capture.time
    n = model.node_count
    checked = 0
    for row in np.flatnonzero(times > 1.82):
        y = model.y0.copy()
        y[: 3 * n] = positions[row].ravel()
        y[3 * n: 6 * n] = velocities[row].ravel()
        assert drive.evaluate(float(times[row]), y, np.zeros_like(y), *refs,
                              *model_switches(model)[1:])
        touching = work.slot_delta > 0.0
        if not touching.any():
            continue
        normal = work.slot_fn[touching, None] * work.slot_normal[touching]
        friction = np.where(work.slot_slip[touching, None] >= 0, work.slot_ft[touching], 0.0)
        on_nodes = (normal + friction).sum(axis=0)
        scale = np.abs(normal).sum()
        np.testing.assert_allclose(work.body_force[0], -on_nodes, atol=1e-12 * scale)
        checked += 1
    assert checked > 3

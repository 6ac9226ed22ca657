"""Scenario input: every bad field is rejected up front with a one-line ScenarioError naming
the field and what is allowed; overrides; TOML round trip; built-in scenarios (docs/model.md §9, 11:
materials and pairs are data; scenarios are validated before any work)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from tethernet.model.scenario import (Scenario, ScenarioDeprecationWarning, ScenarioError,
                                      builtin_names, builtin_path, load_scenario,
                                      parse_override)
from tethernet.model.system import assemble

SRC = Path(__file__).resolve().parents[1] / "src"

TITANIUM = {"density": 4500.0, "young_modulus": 110e9, "shear_modulus": 44e9,
            "poisson_ratio": 0.34}

# (scenario dict, field named in the message, a fragment of what is allowed)
BAD_INPUTS = [
    pytest.param({"bogus": 1}, "bogus", "allowed", id="unknown-top-level-key"),
    pytest.param({"net": {"bogus": 1}}, "net.bogus", "allowed", id="unknown-nested-key"),
    pytest.param({"contact": {"normal_model": "linear"}}, "contact.normal_model", "allowed",
                 id="unknown-nested-key-2"),
    pytest.param({"duration": "abc"}, "duration", "number", id="string-for-number"),
    pytest.param({"net": {"mesh_length": "1 m"}}, "net.mesh_length", "number",
                 id="string-for-length"),
    pytest.param({"net": {"nodes_per_side": 6.0}}, "net.nodes_per_side", "integer",
                 id="float-for-nodes_per_side"),
    pytest.param({"net": {"nodes_per_side": True}}, "net.nodes_per_side", "integer",
                 id="bool-for-nodes_per_side"),
    pytest.param({"net": {"nodes_per_side": 1}}, "net.nodes_per_side", ">= 2", id="Ns<2"),
    pytest.param({"net": {"corner_mass": -0.5}}, "net.corner_mass", ">= 0",
                 id="negative-mass"),
    pytest.param({"net": {"mesh_length": -1.0}}, "net.mesh_length", "> 0",
                 id="negative-length"),
    pytest.param({"net": {"corner_thread_length": 0.0}}, "net.corner_thread_length", "> 0",
                 id="zero-length"),
    pytest.param({"net": {"thread_radius": -1e-3}}, "net.thread_radius", "> 0",
                 id="negative-radius"),
    pytest.param({"integrator": {"dopri5": {"rtol": 0.0}}}, "integrator.dopri5.rtol", "> 0",
                 id="rtol=0"),
    pytest.param({"integrator": {"dopri5": {"atol": -1e-6}}}, "integrator.dopri5.atol", "> 0",
                 id="atol<0"),
    pytest.param({"integrator": {"dopri5": {"norm": "l2"}}}, "integrator.dopri5.norm", "'rms'",
                 id="unknown-norm"),
    pytest.param({"integrator": {"dopri5": {"time_step": 1e-4}}},
                 "integrator.dopri5.time_step", "atol, norm, rtol", id="option-in-wrong-table"),
    pytest.param({"integrator": {"semi_implicit": 1e-4}}, "integrator.semi_implicit", "table",
                 id="value-for-option-table"),
    pytest.param({"integrator": {"method": "semi-implicit",
                                 "semi_implicit": {"contact_resolution": 2.0}}},
                 "integrator.semi_implicit.contact_resolution", "(0, 2)",
                 id="contact_resolution=2"),
    pytest.param({"integrator": {"bristle_atol": 0.0}}, "integrator.bristle_atol", "> 0",
                 id="bristle_atol=0"),
    pytest.param({"integrator": {"bristle_rtol": -1e-4}}, "integrator.bristle_rtol", ">= 0",
                 id="bristle_rtol<0"),
    pytest.param({"duration": 0.0}, "duration", "> 0", id="duration=0"),
    pytest.param({"duration": -1.0}, "duration", "> 0", id="duration<0"),
    pytest.param({"duration": math.nan}, "duration", "number", id="duration=nan"),
    pytest.param({"output": {"interval": 0.0}}, "output.interval", "> 0", id="interval=0"),
    pytest.param({"net": {"material": "steel"}}, "net.material", "kevlar",
                 id="unknown-material"),
    pytest.param({"debris": [{"material": "unobtainium"}]}, "debris[0].material", "aluminium",
                 id="unknown-debris-material"),
    pytest.param({"contact": {"normal": "hertz"}}, "contact.normal", "hunt_crossley",
                 id="unknown-normal-model"),
    pytest.param({"contact": {"friction": "viscous"}}, "contact.friction", "bristle",
                 id="unknown-friction-model"),
    pytest.param({"contact": {"geometry": "mesh"}}, "contact.geometry", "closest_point",
                 id="unknown-geometry-mode"),
    pytest.param({"materials": {"titanium": TITANIUM}, "debris": [{"material": "titanium"}]},
                 "debris[0].material", "contact_pairs", id="material-pair-without-properties"),
    pytest.param({"contact": {"net_stiffness_factor": 0.0}}, "contact.net_stiffness_factor",
                 "> 0", id="net_stiffness_factor=0"),
    pytest.param({"contact": {"net_stiffness_factor": -0.1}}, "contact.net_stiffness_factor",
                 "> 0", id="net_stiffness_factor<0"),
    pytest.param({"net": {"beta": "fast"}}, "net.beta", "auto", id="beta-string"),
    pytest.param({"net": {"beta": -1.0}}, "net.beta", ">= 0", id="beta<0"),
    pytest.param({"debris": [{"type": "torus"}]}, "debris[0].type", "cylinder",
                 id="unknown-debris-type"),
    pytest.param({"debris": [{"radius": -1.0}]}, "debris[0].radius", "> 0",
                 id="negative-debris-radius"),
    pytest.param({"initial": {"center": [0.0, 0.0]}}, "initial.center", "3",
                 id="vector-of-two"),
    pytest.param({"contact": {"self_contact": "yes"}}, "contact.self_contact", "true",
                 id="string-for-bool"),
    pytest.param({"net": [1]}, "net", "table", id="list-for-table"),
]


def _check_message(exc: ScenarioError, field: str, allowed: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, f"message is not one line: {msg!r}"
    assert field in msg, f"message does not name {field!r}: {msg!r}"
    assert allowed in msg, f"message does not say what is allowed ({allowed!r}): {msg!r}"


@pytest.mark.parametrize("data, field, allowed", BAD_INPUTS)
def test_bad_input_rejected(data, field, allowed):
    """Each bad field raises ScenarioError (one line, naming the field, saying what is
    allowed) at load time, before any work starts."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(data)
    _check_message(info.value, field, allowed)


@pytest.mark.parametrize("data, field", [
    pytest.param({"duration": math.inf}, "duration", id="duration=inf"),
    pytest.param({"net": {"mesh_length": math.inf}}, "net.mesh_length", id="mesh_length=inf"),
])
def test_infinite_values_rejected(data, field):
    """BUG (reported): an infinite duration or mesh length is not a physical input and must be
    a ScenarioError at load time; today it loads and fails later inside assemble()
    (OverflowError in output_times, ValueError in the eigen-solver)."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(data)
    _check_message(info.value, field, "")


def test_pair_with_properties_accepted():
    """docs/model.md §9: a new material with its [[contact_pairs]] entries is plain data and
    loads."""
    s = load_scenario({"materials": {"titanium": TITANIUM},
                       "debris": [{"material": "titanium"}],
                       "contact_pairs": [
                           {"materials": ["kevlar", "titanium"], "alpha_c": 0.07, "mu_s": 0.3},
                           {"materials": ["aluminium", "titanium"], "alpha_c": 0.2}]})
    pairs = s.pair_table()
    p = pairs[("kevlar", "titanium")]
    assert p.alpha_c == 0.07 and p.mu_s == 0.3
    assert p.mu_k == pytest.approx(0.3 / 1.25)  # docs/model.md §9: mu_k = mu_s / 1.25 by default
    assert s.material_table()["titanium"].young_modulus == 110e9


def test_debris_overlapping_net_rejected_by_assemble():
    """docs/model.md §6 (contacts need an onset): debris overlapping the net at t = 0 is an input
    error, raised by assemble() as a one-line ScenarioError naming the debris."""
    s = load_scenario("capture", {"debris.0.center": [0.0, 0.0, 0.0]})
    with pytest.raises(ScenarioError) as info:
        assemble(s)
    _check_message(info.value, "debris[0]", "center")


@pytest.mark.parametrize("override", [
    pytest.param({"net.nodes_per_side.x": 1}, id="through-an-integer"),
    pytest.param({"duration.x": 1.0}, id="through-a-float"),
])
def test_override_through_a_scalar_is_a_scenario_error(override):
    """BUG (reported): an override whose dotted path runs through a scalar field is bad
    input and must be a ScenarioError naming the key; today model/scenario.py::_set_path
    raises TypeError (and the CLI would print a traceback instead of exiting with code 2)."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("deployment", override)
    assert "\n" not in str(info.value)
    assert next(iter(override)).split(".")[0] in str(info.value)


def test_override_bad_list_index():
    """A list index beyond the list in an override is a ScenarioError naming the key."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("capture", {"debris.5.radius": 2.0})
    assert "debris.5" in str(info.value)


def test_parse_override_values():
    """--set KEY=VALUE: VALUE is read as TOML (integers, floats, lists, booleans); a bare word
    is a string."""
    assert parse_override("net.nodes_per_side=11") == ("net.nodes_per_side", 11)
    assert parse_override("duration = 0.05") == ("duration", 0.05)
    assert parse_override("contact.normal=lee_wang") == ("contact.normal", "lee_wang")
    assert parse_override("initial.center=[0, 0, 1.5]") == ("initial.center", [0, 0, 1.5])
    assert parse_override("contact.self_contact=false") == ("contact.self_contact", False)
    with pytest.raises(ScenarioError):
        parse_override("duration")


def test_dotted_overrides_apply():
    """Dotted overrides reach nested fields and list items, and are validated like the file."""
    over = dict(parse_override(x) for x in ["net.nodes_per_side=11", "contact.normal=lee_wang",
                                            "debris.0.radius=1.5", "duration=0.5"])
    s = load_scenario("capture", over)
    assert s.net.nodes_per_side == 11
    assert s.contact.normal == "lee_wang"
    assert s.debris[0].radius == 1.5
    assert s.duration == 0.5
    model = assemble(s)
    assert model.node_count == 11 * 11 + 4
    with pytest.raises(ScenarioError) as info:
        load_scenario("capture", dict([parse_override("net.nodes_per_side=1")]))
    _check_message(info.value, "net.nodes_per_side", ">= 2")


@pytest.mark.parametrize("name", ["deployment", "capture", "ground-impact", "free-flight"])
def test_builtin_scenarios_load_and_round_trip(name, tmp_path):
    """Every built-in scenario loads, assembles, and survives to_toml -> load unchanged."""
    s = load_scenario(name)
    assert isinstance(s, Scenario) and s.name == name
    assemble(s)
    path = tmp_path / f"{name}.toml"
    path.write_text(s.to_toml())
    assert load_scenario(path) == s


def test_round_trip_with_everything(tmp_path):
    """to_toml -> load keeps materials, pairs, applied forces (an infinite end time too),
    windows and every changed default."""
    s = load_scenario({
        "name": "everything", "duration": 0.7,
        "net": {"nodes_per_side": 4, "beta": 1e-3, "corner_mass": 0.25},
        "initial": {"fold": 0.75, "spin_rate": 1.5, "velocity": [0.1, 0.0, -0.2]},
        "environment": {"gravity": [0.0, 0.0, -1.62]},
        "applied_forces": [{"node": 3, "force": [0.0, 1.0, 0.0], "rate": [0.1, 0.0, 0.0],
                            "start": 0.1}],
        "materials": {"titanium": TITANIUM},
        "contact_pairs": [{"materials": ["kevlar", "titanium"], "alpha_c": 0.07},
                          {"materials": ["aluminium", "titanium"], "mu_s": 0.5, "mu_k": 0.3}],
        "debris": [{"type": "cylinder", "center": [0.0, 0.0, -3.0], "material": "titanium"},
                   {"type": "ground", "center": [0.0, 0.0, -10.0]}],
        "contact": {"normal": "zhang_sharf", "friction": "johnson", "geometry": "faces"},
        "integrator": {"dopri5": {"rtol": 1e-7, "norm": "rms"}},
        "output": {"interval": 0.02, "windows": [[0.1, 0.2, 0.001]]},
    })
    assert math.isinf(s.applied_forces[0].end)
    path = tmp_path / "everything.toml"
    path.write_text(s.to_toml())
    back = load_scenario(path)
    assert back == s
    assert load_scenario(back.to_dict()) == s


def test_builtin_names():
    """The four built-in scenarios of docs/model.md §11 ship with the package."""
    assert set(builtin_names()) >= {"deployment", "capture", "ground-impact", "free-flight"}


def test_unknown_scenario_name():
    """A name that is neither built in nor a file is a one-line ScenarioError listing the
    built-in scenarios."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("no-such-scenario")
    _check_message(info.value, "no-such-scenario", "deployment")


# -- the method options: [integrator.dopri5], [integrator.semi_implicit] --------------------

SEMI = {"integrator.method": "semi-implicit"}


def test_method_tables_fill_the_flat_attributes():
    """``[integrator.dopri5]`` and ``[integrator.semi_implicit]`` are read into the
    integrator's own attributes (``s.integrator.rtol``, ``.time_step``...)."""
    s = load_scenario({"integrator": {"dopri5": {"rtol": 1e-7, "atol": 1e-8, "norm": "rms"}}})
    assert (s.integrator.rtol, s.integrator.atol, s.integrator.norm) == (1e-7, 1e-8, "rms")
    s = load_scenario({"integrator": {"method": "semi-implicit", "semi_implicit": {
        "time_step": 1e-4, "contact_resolution": 0.5}}})
    assert (s.integrator.time_step, s.integrator.contact_resolution) == (1e-4, 0.5)
    rkc = load_scenario("capture", {"integrator.method": "dopri5-rkc",
                                    "integrator.dopri5.rtol": 1e-7})
    assert rkc.integrator.rtol == 1e-7  # dopri5-rkc is dopri5 with the damping sub-flow


def test_set_a_method_option():
    """``--set integrator.dopri5.rtol=1e-7`` (as the command line parses it)."""
    s = load_scenario("capture", dict([parse_override("integrator.dopri5.rtol=1e-7")]))
    assert s.integrator.rtol == 1e-7


@pytest.mark.parametrize("data, overrides", [
    pytest.param({"integrator": {"rtol": 1e-7}}, {}, id="file"),
    pytest.param({}, {"integrator.rtol": 1e-7}, id="override"),
    pytest.param({"integrator": {"dopri5": {"rtol": 1e-3}}}, {"integrator.rtol": 1e-7},
                 id="override-over-table"),
])
def test_flat_options_of_earlier_versions_still_work(data, overrides):
    """``integrator.rtol`` (before the method tables) is read as ``integrator.dopri5.rtol``,
    with a deprecation warning naming the new key."""
    with pytest.warns(ScenarioDeprecationWarning, match=r"integrator\.dopri5\.rtol"):
        s = load_scenario(data, overrides)
    assert s.integrator.rtol == 1e-7


def test_flat_and_table_option_both_given():
    with pytest.raises(ScenarioError) as info, pytest.warns(ScenarioDeprecationWarning):
        load_scenario({"integrator": {"rtol": 1e-7, "dopri5": {"rtol": 1e-8}}})
    _check_message(info.value, "integrator.rtol", "integrator.dopri5.rtol")


def test_deprecation_is_said_once_per_process():
    """A process that loads a scenario with a flat option many times (a campaign's worker)
    says so once, on stderr, though Python hides DeprecationWarning outside ``__main__``."""
    code = ("from tethernet.model.scenario import load_scenario\n"
            "for _ in range(3):\n"
            "    load_scenario('capture', {'integrator.rtol': 1e-7})\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(SRC)}, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stderr.count("ScenarioDeprecationWarning") == 1, p.stderr


@pytest.mark.parametrize("overrides, field, allowed", [
    pytest.param({"integrator.semi_implicit.time_step": 1e-4}, "integrator.semi_implicit",
                 "'semi-implicit'", id="time_step-with-dopri5"),
    pytest.param({"integrator.method": "dopri5-rkc",
                  "integrator.semi_implicit.contact_resolution": 0.5},
                 "integrator.semi_implicit.contact_resolution", "'semi-implicit'",
                 id="contact_resolution-with-dopri5-rkc"),
    pytest.param({**SEMI, "integrator.dopri5.rtol": 1e-7}, "integrator.dopri5.rtol",
                 "'dopri5', 'dopri5-rkc', 'imex' or 'scipy'", id="rtol-with-semi-implicit"),
])
def test_option_of_another_method_refused(overrides, field, allowed):
    """An option the chosen method does not read is refused, naming it, the method and the
    methods it applies to (rather than silently ignored)."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("capture", overrides)
    _check_message(info.value, field, allowed)
    assert "integrator.method" in str(info.value)


def test_option_of_another_method_at_its_default_is_accepted():
    """A table of another method that keeps the defaults changes nothing and loads, so that a
    written scenario can switch method by an override."""
    semi = load_scenario("capture", {**SEMI, "integrator.semi_implicit.time_step": 1e-4,
                                     "integrator.semi_implicit.contact_resolution": 0.5})
    base = load_scenario("capture", SEMI).to_dict()
    assert load_scenario(base, {"integrator.method": "dopri5"}).integrator.method == "dopri5"
    with pytest.raises(ScenarioError):  # not once a value is changed
        load_scenario(semi.to_dict(), {"integrator.method": "dopri5"})


def test_written_scenario_holds_the_tables_of_its_method():
    """``to_toml`` writes the method options in their table, only those of the method."""
    text = load_scenario("capture").to_toml()
    assert "[integrator.dopri5]" in text and "semi_implicit" not in text
    semi = load_scenario("capture", {**SEMI, "integrator.semi_implicit.time_step": 1e-4})
    text = semi.to_toml()
    assert "[integrator.semi_implicit]\ntime_step = 0.0001\ncontact_resolution = 0.25" in text
    assert "dopri5" not in text and "\nrtol" not in text


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_scenarios_use_the_current_keys(name):
    """No built-in scenario uses a deprecated key (their comments name the current ones)."""
    text = builtin_path(name).read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioDeprecationWarning)
        load_scenario(name)
    for old in ("rtol", "atol", "norm", "time_step", "contact_resolution"):
        assert f"integrator.{old}" not in text, old


def test_builtin_campaigns_use_the_current_keys():
    from tethernet.campaign import builtin_campaigns
    from tethernet.campaign.spec import builtin_campaign_path

    for name in builtin_campaigns():
        text = builtin_campaign_path(name).read_text()
        for old in ("rtol", "atol", "norm", "time_step", "contact_resolution"):
            assert f"integrator.{old}" not in text, (name, old)


@pytest.mark.parametrize("overrides, named", [
    pytest.param({}, "with debris and contact.self_contact = true:", id="capture"),
    pytest.param({"contact.self_contact": False}, "with debris:", id="debris-only"),
])
def test_scipy_with_contact_refused(overrides, named):
    """``integrator.method = "scipy"`` runs only without contact: refused at validation,
    naming what has contact and the methods that handle it."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("capture", {"integrator.method": "scipy", **overrides})
    _check_message(info.value, "integrator.method = 'scipy'", "'dopri5'")
    assert named in str(info.value)


def test_scipy_without_contact_accepted():
    s = load_scenario("deployment", {"integrator.method": "scipy", "contact.self_contact": False})
    assert s.integrator.method == "scipy" and not s.debris

"""Campaigns: sampling, grids, capture metrics, running (process pool and Dask), resuming."""

from __future__ import annotations

import copy
import itertools
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tethernet.campaign import CampaignError, builtin_campaigns, enclosure, load_campaign
from tethernet.campaign.design import design_points
from tethernet.campaign.execute import error_row, execute_run, read_rows, run_campaign
from tethernet.campaign.metrics import cylinder_points, opening_ratio
from tethernet.campaign.report import campaign_report, probability_bins, wilson_interval
from tethernet.campaign.spec import from_dict, run_overrides
from tethernet.campaign.table import TIME_COLUMNS, read_table
from tethernet.model.scenario import ScenarioDeprecationWarning

pytestmark = pytest.mark.slow  # campaigns of whole runs in worker processes

# shortened captures: first contact at 1.82 s, no friction, about 1 s of CPU each
SHORT = {"duration": 2.0, "contact": {"friction": "none"}}


def small_campaign(**changes) -> dict:
    """4 shortened captures: 2 Latin-hypercube samples x 2 contact models."""
    data = {
        "name": "small", "scenario": "capture", "runs": 2, "seed": 7,
        "design": "latin_hypercube", "overrides": copy.deepcopy(SHORT),
        "parameters": [
            {"key": "debris.0.center[0]", "name": "offset", "distribution": "uniform",
             "low": -0.3, "high": 0.3},
            {"key": "initial.corner_mass_velocity", "name": "speed", "apply": "scale",
             "distribution": "normal", "mean": 1.0, "std": 0.03, "low": 0.95, "high": 1.05},
            {"key": "contact.normal", "values": ["hunt_crossley", "linear"]},
        ]}
    data.update(changes)
    return data


def outcome_table(folder: Path) -> dict[str, list]:
    """The table without its wall times, as plain lists."""
    ds = read_table(folder)
    return {name: ds[name].values.tolist() for name in [*ds.coords, *ds.data_vars]
            if name not in TIME_COLUMNS}


def assert_same_tables(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        va, vb = a[name], b[name]
        if va and isinstance(va[0], float):
            np.testing.assert_array_equal(np.array(va), np.array(vb), err_msg=name)
        else:
            assert va == vb, name


# -- sampling ------------------------------------------------------------------------------

def sampling_campaign(design: str, seed: int = 3, runs: int = 16) -> dict:
    return {"scenario": "capture", "runs": runs, "seed": seed, "design": design,
            "parameters": [
                {"key": "debris.0.center[0]", "distribution": "uniform", "low": -0.5,
                 "high": 0.5},
                {"key": "initial.corner_mass_velocity", "apply": "scale",
                 "distribution": "normal", "mean": 1.0, "std": 0.2, "low": 0.8, "high": 1.1},
                {"key": "debris.0.axis", "distribution": "uniform",
                 "low": [-0.2, 0.0, 1.0], "high": [0.2, 0.1, 1.0]},
                {"key": "contact.normal", "distribution": "choice",
                 "values": ["hunt_crossley", "lee_wang", "linear"]},
                {"key": "debris.0.radius", "distribution": "normal", "mean": 1.0,
                 "std": 0.01}]}


@pytest.mark.parametrize("design", ["monte_carlo", "latin_hypercube", "sobol"])
def test_sampling_is_reproducible_and_covers_the_ranges(design):
    c = from_dict(sampling_campaign(design))
    points = design_points(c)
    assert points == design_points(from_dict(sampling_campaign(design)))
    assert points != design_points(from_dict(sampling_campaign(design, seed=4)))
    assert [p["run"] for p in points] == list(range(16))
    names = [p.name for p in c.parameters]
    assert names == ["debris.0.center[0]", "initial.corner_mass_velocity", "debris.0.axis[0]",
                     "debris.0.axis[1]", "debris.0.axis[2]", "contact.normal",
                     "debris.0.radius"]
    col = {n: [p["values"][n] for p in points] for n in names}
    assert all(-0.5 <= v <= 0.5 for v in col["debris.0.center[0]"])
    assert all(0.8 <= v <= 1.1 for v in col["initial.corner_mass_velocity"])
    assert all(-0.2 <= v <= 0.2 for v in col["debris.0.axis[0]"])
    assert all(0.0 <= v <= 0.1 for v in col["debris.0.axis[1]"])
    assert col["debris.0.axis[2]"] == [1.0] * 16
    assert set(col["contact.normal"]) <= {"hunt_crossley", "lee_wang", "linear"}
    # 16 samples cover the range: every quarter of the uniform range is hit
    quarters = {min(int((v + 0.5) / 0.25), 3) for v in col["debris.0.center[0]"]}
    assert quarters == {0, 1, 2, 3}
    assert max(col["debris.0.center[0]"]) - min(col["debris.0.center[0]"]) > 0.7
    if design == "latin_hypercube":  # one sample in each of the 16 strata
        strata = sorted(int((v + 0.5) / (1.0 / 16)) for v in col["debris.0.center[0]"])
        assert strata == list(range(16))
    radius = np.array(col["debris.0.radius"])
    assert abs(radius.mean() - 1.0) < 0.01 and 0.002 < radius.std() < 0.02


def test_the_overrides_of_a_sample():
    c = from_dict(sampling_campaign("monte_carlo"))
    values = design_points(c)[0]["values"]
    ov = run_overrides(c, values)
    assert ov["debris.0.center"] == [values["debris.0.center[0]"], 0.0, -2.0]
    s = values["initial.corner_mass_velocity"]
    assert ov["initial.corner_mass_velocity"] == [s * 1.0, s * 1.0, s * -2.0]
    assert ov["debris.0.axis"] == [values[f"debris.0.axis[{i}]"] for i in range(3)]
    assert ov["contact.normal"] == values["contact.normal"]


def test_grid_designs_enumerate_every_combination():
    grid = {"scenario": "capture", "design": "grid", "parameters": [
        {"key": "contact.normal", "values": ["linear", "hunt_crossley", "lee_wang"]},
        {"key": "contact.friction", "values": ["bristle", "none"]},
        {"key": "debris.0.center[0]", "values": [0.0, 0.5]}]}
    c = from_dict(grid)
    points = design_points(c)
    assert c.total_runs == len(points) == 12
    combos = [tuple(p["values"].values()) for p in points]
    assert sorted(combos) == sorted(itertools.product(
        ["linear", "hunt_crossley", "lee_wang"], ["bristle", "none"], [0.0, 0.5]))
    # crossed with 3 samples: every sample runs at every combination
    crossed = copy.deepcopy(grid)
    crossed.update(design="sobol", runs=4, seed=1)
    crossed["parameters"].append({"key": "duration", "distribution": "uniform", "low": 1.0,
                                  "high": 2.0})
    points = design_points(from_dict(crossed))
    assert len(points) == 48
    for i in range(4):
        mine = [p for p in points if p["sample"] == i]
        assert len(mine) == 12
        assert len({p["values"]["duration"] for p in mine}) == 1
        assert sorted(tuple(p["values"][k] for k in ("contact.normal", "contact.friction",
                                                      "debris.0.center[0]")) for p in mine) \
            == sorted(itertools.product(["linear", "hunt_crossley", "lee_wang"],
                                        ["bristle", "none"], [0.0, 0.5]))


# -- bad campaign files --------------------------------------------------------------------

def _with_param(**fields):
    data = small_campaign()
    data["parameters"] = [fields, {"key": "initial.spin_rate", "distribution": "uniform",
                                   "low": 0.0, "high": 0.1}]
    return data


BAD = [
    ({**small_campaign(), "run": 3}, r"run is not a known field; allowed: name"),
    ({k: v for k, v in small_campaign().items() if k != "scenario"}, r"scenario is missing"),
    (small_campaign(scenario="captur"), r"scenario = 'captur' is neither a built-in"),
    (small_campaign(design="random"), r"design = 'random' is not allowed"),
    (small_campaign(runs=0), r"runs = 0 is not allowed"),
    ({k: v for k, v in small_campaign().items() if k != "seed"}, r"seed is missing"),
    (small_campaign(overrides={"contact": {"friction": "coulomb"}}),
     r"overrides: contact.friction = 'coulomb' is not allowed"),
    (_with_param(key="contact.normall", values=["linear"]), r"contact.normall is not a known"),
    (_with_param(key="debris.0.center[3]", distribution="uniform", low=0, high=1),
     r"debris.0.center has 3 components"),
    (_with_param(key="debris.1.center[0]", distribution="uniform", low=0, high=1),
     r"debris.1 is not an index of the list"),
    (_with_param(key="duration[0]", distribution="uniform", low=0, high=1),
     r"duration is not a vector of numbers"),
    (_with_param(key="debris.0.center", distribution="uniform", low=0, high=1),
     r"debris.0.center' is a vector of 3"),
    (_with_param(key="debris.0.center", distribution="uniform", low=[0, 0], high=[1, 1]),
     r"parameters\[0\].low = \[0.0, 0.0\] is not allowed: expected 3 numbers"),
    (_with_param(key="duration", distribution="uniform", low=2.0, high=1.0),
     r"parameters\[0\].low = 2.0 is not allowed: expected low <= high"),
    (_with_param(key="duration", distribution="gauss", mean=1.0, std=0.1),
     r"parameters\[0\].distribution = 'gauss' is not allowed"),
    (_with_param(key="duration", distribution="normal", mean=1.0),
     r"parameters\[0\].std is missing"),
    (_with_param(key="duration", distribution="uniform", low=1.0, high=2.0, mean=1.5),
     r"parameters\[0\].mean is not allowed with distribution = 'uniform'"),
    (_with_param(key="duration", distribution="uniform", low=1.0, high="2"),
     r"parameters\[0\].high = '2' is not allowed: expected a finite number"),
    (_with_param(key="contact.normal", values=["linear", "hunt_crosley"]),
     r"parameter contact.normal \(contact.normal\), value 'hunt_crosley': contact.normal = "
     r"'hunt_crosley' is not allowed: expected one of"),
    (_with_param(key="contact.normal", values=[]), r"parameters\[0\].values = \[\] is not"),
    (_with_param(key="contact.normal", values=["linear", 1]), r"mixes number and string"),
    (_with_param(key="net.nodes_per_side", distribution="uniform", low=4, high=8),
     r"net.nodes_per_side \(net.nodes_per_side\): no sample loads; e.g. net.nodes_per_side = "
     r"6.0 is not allowed: expected an integer"),
    (_with_param(key="contact.normal", distribution="uniform", low=0, high=1),
     r"no sample loads; e.g. contact.normal = 0.5 is not allowed"),
    (_with_param(key="contact.normal", apply="scale", distribution="uniform", low=0, high=1),
     r"apply = 'scale' needs a numeric base value"),
    (_with_param(distribution="uniform", low=0, high=1), r"parameters\[0\].key is missing"),
    (_with_param(key="debris..center", distribution="uniform", low=0, high=1),
     r"parameters\[0\].key = 'debris..center' is not allowed"),
    (small_campaign(parameters=[{"key": "duration", "distribution": "uniform", "low": 1,
                                 "high": 2},
                                {"key": "duration", "distribution": "uniform", "low": 1,
                                 "high": 2}]), r"parameter name 'duration' appears twice"),
    (small_campaign(parameters=[{"key": "debris.0.center[0]", "distribution": "uniform",
                                 "low": 0, "high": 1, "name": "a"},
                                {"key": "debris.0.center", "apply": "scale", "name": "b",
                                 "distribution": "uniform", "low": 0.9, "high": 1.1}]),
     r"debris.0.center is varied as a whole \(b\) and by component \(a\)"),
    (small_campaign(design="grid"), r"design = 'grid' needs every parameter to be a list"),
    ({**small_campaign(), "parameters": [{"key": "contact.normal", "values": ["linear"]}]},
     r"runs = 2 is not allowed: with only lists of values"),
    (small_campaign(parameters=[]), r"parameters is missing"),
    (small_campaign(overrides={"output": {"record": ["energy"]}}),
     r"output.record = \['energy'\] is not allowed in a campaign: the capture metrics need"),
]


@pytest.mark.parametrize("data,message", BAD, ids=[m[:30] for _, m in BAD])
def test_bad_campaigns_get_clear_errors(data, message):
    with pytest.raises(CampaignError, match=message):
        from_dict(data)


def test_deprecated_parameter_key_is_read_in_its_current_form():
    """A parameter on a flat method option of earlier versions (``integrator.rtol``), scaled
    from its base value, varies ``integrator.dopri5.rtol`` (with a deprecation warning)."""
    data = small_campaign(parameters=[{"key": "integrator.rtol", "apply": "scale",
                                       "distribution": "uniform", "low": 0.5, "high": 2.0}])
    with pytest.warns(ScenarioDeprecationWarning, match=r"integrator\.dopri5\.rtol"):
        c = from_dict(data)
    (p,) = c.parameters
    assert (p.name, p.key) == ("integrator.rtol", "integrator.dopri5.rtol")
    assert run_overrides(c, {p.name: 2.0})[p.key] == pytest.approx(2e-6)


def test_bad_campaign_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('scenario = "capture"\nruns = [\n')
    with pytest.raises(CampaignError, match=r"bad.toml: invalid TOML"):
        load_campaign(bad)
    with pytest.raises(CampaignError, match=r"neither a built-in campaign"):
        load_campaign(tmp_path / "missing.toml")
    # a scenario path is looked for beside the campaign file
    (tmp_path / "mine.toml").write_text('name = "mine"\nduration = 0.5\n[net]\n'
                                        'nodes_per_side = 3\n')
    good = tmp_path / "c.toml"
    good.write_text('scenario = "mine.toml"\nruns = 2\nseed = 1\n[[parameters]]\n'
                    'key = "duration"\ndistribution = "uniform"\nlow = 0.1\nhigh = 0.2\n')
    c = load_campaign(good)
    assert c.base["net"]["nodes_per_side"] == 3 and c.total_runs == 2


def test_builtin_campaigns_load():
    names = builtin_campaigns()
    assert {"capture-dispersion", "contact-grid"} <= set(names)
    for name in names:
        c = load_campaign(name)
        assert c.total_runs >= 1 and c.parameters
    grid = load_campaign("contact-grid")
    assert grid.total_runs == len(design_points(grid)) == 24


# -- capture metrics -----------------------------------------------------------------------

CENTER, AXIS, R, H = np.array([0.3, -0.2, -2.0]), np.array([0.0, 0.0, 1.0]), 1.0, 2.0


def _cylinder():
    """The test cylinder's points and volume for :func:`enclosure`."""
    return cylinder_points(CENTER, AXIS, R, H), math.pi * R * R * H


def wrapped_net(shift=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A 6x6 net wrapped around the cylinder (on a sphere of radius 1.6 about its centre), its
    four corner masses closed together under it."""
    k = np.arange(36)
    theta = np.arccos(1 - 2 * (k + 0.5) / 36)
    phi = math.pi * (1 + 5 ** 0.5) * k
    pts = 1.6 * np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                                 np.cos(theta)])
    corners = np.array([[0.1, 0.1, -1.7], [-0.1, 0.1, -1.7], [0.1, -0.1, -1.7],
                        [-0.1, -0.1, -1.7]])
    return np.vstack([pts, corners]) + CENTER + np.asarray(shift)


def test_a_net_wrapped_around_the_debris_encloses_it():
    m = enclosure(wrapped_net(), CENTER, *_cylinder())
    assert m["enclosed"] and m["capture_index"] == 1.0
    assert m["centre_depth_m"] > 1.4
    assert 2.0 < m["hull_volume_ratio"] < 3.0  # sphere of 1.6 m over a cylinder of 2 pi m^3
    assert opening_ratio(wrapped_net()[-4:], CENTER, AXIS, R) < 0.5


def test_a_net_that_missed_the_debris_does_not_enclose_it():
    m = enclosure(wrapped_net(shift=(5.0, 0.0, 0.0)), CENTER, *_cylinder())
    assert not m["enclosed"] and m["capture_index"] == 0.0
    assert -5.0 < m["centre_depth_m"] < -3.0  # about 5 - 1.6 m outside
    # a net that covers only the top half of the debris
    top = wrapped_net()
    top[:, 2] = np.maximum(top[:, 2], CENTER[2])
    half = enclosure(top, CENTER, *_cylinder())
    assert 0.4 < half["capture_index"] < 0.6
    # a flat net (no volume) encloses nothing and does not raise
    flat = wrapped_net()
    flat[:, 2] = -0.5
    m = enclosure(flat, CENTER, *_cylinder())
    assert not m["enclosed"] and m["capture_index"] == 0.0 and m["centre_depth_m"] < 0


def test_the_index_points_fill_the_cylinder_evenly():
    pts = cylinder_points([0, 0, 0], [1.0, 1.0, 0.0], 2.0, 3.0)
    a = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    z = pts @ a
    r = np.linalg.norm(pts - np.outer(z, a), axis=1)
    assert len(pts) == 1024 and np.all(np.abs(z) < 1.5) and np.all(r < 2.0)
    assert abs(np.mean(r ** 2) - 2.0) < 1e-9  # equal-volume cells: E[r^2] = R^2 / 2
    assert abs(np.mean(z)) < 1e-12


def test_wilson_interval():
    lo, hi = wilson_interval(0, 4)
    assert lo == 0.0 and hi == pytest.approx(0.4899, abs=1e-4)
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


# -- running -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def process_campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "small"
    result = run_campaign(from_dict(small_campaign()), out=out, executor="process", workers=2)
    return out, result


def test_a_small_campaign_runs_end_to_end(process_campaign):
    out, result = process_campaign
    assert result["executed"] == result["total"] == 4 and result["ok"] == 4
    ds = read_table(out)
    assert ds.sizes["run"] == 4
    assert {"offset", "speed", "contact.normal", "sample"} <= set(ds.coords)
    assert ds["contact.normal"].values.tolist() == ["hunt_crossley", "linear"] * 2
    assert ds["status"].values.tolist() == ["ok"] * 4
    assert np.all(np.abs(ds["first_contact_s"].values - 1.8) < 0.15)
    assert np.all(np.isnan(ds["closure_s"].values)) and not ds["closed"].values.any()
    assert not ds["captured"].values.any()
    assert np.all(ds["peak_contact_force_N"].values > 100)
    assert np.all(ds["peak_thread_tension_N"].values > 0)
    assert np.all((ds["capture_index"].values >= 0) & (ds["capture_index"].values <= 1))
    assert np.all(ds["wall_time_s"].values > 0)
    assert ds.attrs["runs_total"] == 4 and ds["offset"].attrs["key"] == "debris.0.center[0]"
    overrides = json.loads(ds["overrides"].values[1])
    assert overrides["contact.normal"] == "linear" and overrides["duration"] == 2.0
    csv_lines = (out / "summary.csv").read_text().splitlines()
    assert len(csv_lines) == 5 and csv_lines[0].startswith("run,sample,offset,speed,")
    assert not (out / "runs").exists()  # per-run results only with keep_runs


def test_the_same_campaign_on_a_dask_cluster_gives_the_same_table(process_campaign,
                                                                   tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")  # inherited by the workers the cluster spawns
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        result = run_campaign(from_dict(small_campaign()), out=tmp_path / "dask",
                              executor="dask", scheduler=cluster.scheduler_address)
    assert result["executed"] == 4 and result["ok"] == 4
    assert_same_tables(outcome_table(process_campaign[0]), outcome_table(tmp_path / "dask"))


def test_resuming_redoes_nothing(process_campaign, tmp_path):
    out = tmp_path / "resumed"
    shutil.copytree(process_campaign[0], out)
    before = outcome_table(out)
    (out / "rows" / "run-000002.json").unlink()
    (out / "summary.nc").unlink()
    result = run_campaign(from_dict(small_campaign()), out=out, executor="serial")
    assert result["executed"] == 1 and result["done"] == 4
    assert_same_tables(before, outcome_table(out))
    assert run_campaign(from_dict(small_campaign()), out=out, executor="serial")[
        "executed"] == 0
    # a different campaign in the same folder is refused
    with pytest.raises(CampaignError, match=r"holds a different campaign \(seed differs"):
        run_campaign(from_dict(small_campaign(seed=8)), out=out, executor="serial")


def test_failed_runs_are_recorded_and_the_campaign_goes_on(tmp_path, monkeypatch):
    from tethernet import runner
    from tethernet.runner import IntegrationError

    real_run = runner.run

    def flaky_run(scenario, overrides=None, out="x", **kw):
        if overrides.get("contact.normal") == "linear":
            raise IntegrationError(f"step size collapsed (results so far kept in {out})")
        return real_run(scenario, overrides=overrides, out=out, **kw)

    monkeypatch.setattr(runner, "run", flaky_run)
    data = {"name": "failing", "scenario": "capture", "runs": 2, "seed": 1,
            "overrides": {"duration": 0.02, "contact.friction": "none"},
            "parameters": [
                # valid only in a sliver near 0: every draw here is negative
                {"key": "debris.0.radius", "distribution": "uniform", "low": -1.0,
                 "high": 1e-9},
                {"key": "contact.normal", "values": ["hunt_crossley", "linear"]}]}
    result = run_campaign(from_dict(data), out=tmp_path / "f", executor="serial")
    assert result["executed"] == 4 and result["failed"] == 4
    ds = read_table(tmp_path / "f")
    assert ds["status"].values.tolist() == ["ScenarioError", "IntegrationError"] * 2
    assert all("debris[0].radius" in e and "is not allowed" in e
               for e in ds["error"].values[::2])
    assert all("results not kept" in e for e in ds["error"].values[1::2])
    assert np.all(np.isnan(ds["capture_index"].values))
    assert ds["contact_count"].values.tolist() == [-1] * 4
    # a run with a good sample works in the same campaign
    data["parameters"][0].update(low=0.5, high=1.0)
    result = run_campaign(from_dict(data), out=tmp_path / "g", executor="serial",
                          keep_runs=True)
    assert result["ok"] == 2 and result["failed"] == 2
    assert (tmp_path / "g" / "runs" / "run-000000" / "results.h5").is_file()


def dying_worker(task):
    """A worker that dies on run 1 (as a segfault would) and is quick on the others."""
    if task["run"] == 1:
        os._exit(3)
    row = error_row(task, "", "ok")
    row["wall_time_s"] = 0.0
    return row


def test_a_worker_that_dies_fails_only_its_run(tmp_path):
    data = small_campaign(runs=3)
    data["parameters"] = data["parameters"][:1]
    result = run_campaign(from_dict(data), out=tmp_path / "d", executor="process", workers=2,
                          worker=dying_worker)
    rows = read_rows(tmp_path / "d")
    assert sorted(rows) == [0, 1, 2]
    assert rows[1]["status"] == "WorkerDied"
    assert rows[0]["status"] == rows[2]["status"] == "ok"
    assert result["failed"] == 1


def always_dying_worker(task):
    os._exit(3)


def test_workers_that_always_die_stop_the_campaign(tmp_path):
    data = small_campaign(runs=4)
    data["parameters"] = data["parameters"][:1]
    with pytest.raises(CampaignError, match=r"worker processes died on 3 runs in a row"):
        run_campaign(from_dict(data), out=tmp_path / "d", executor="process", workers=1,
                     worker=always_dying_worker)
    assert read_rows(tmp_path / "d") == {}  # nothing recorded: a rerun redoes them all


def test_execute_run_reports_bad_overrides():
    task = {"run": 0, "sample": 0, "values": {}, "base": load_campaign("contact-grid").base,
            "overrides": {"contact.normal": "nope"}, "keep_dir": None}
    row = execute_run(task)
    assert row["status"] == "ScenarioError" and "contact.normal = 'nope'" in row["error"]


# -- report and command line ---------------------------------------------------------------

def test_report(process_campaign, tmp_path):
    out, _ = process_campaign
    result = campaign_report(out, out=tmp_path / "report")
    for path in result["figures"] + result["tables"]:
        assert path.is_file() and path.stat().st_size > 1000 or path.suffix == ".csv"
    assert result["summary"][0].startswith("campaign small: 4 of 4 runs done, 4 ok")
    ds = read_table(out)
    bins = probability_bins(ds, "contact.normal", "enclosed")
    assert [b["centre"] for b in bins] == ["hunt_crossley", "linear"]
    assert all(b["n"] == 2 for b in bins)
    bins = probability_bins(ds, "offset", "captured", bins=2)
    assert sum(b["n"] for b in bins) == 4 and all(b["k"] == 0 for b in bins)


def test_command_line(process_campaign, tmp_path, capsys):
    import argparse

    from tethernet.campaign.cli import add_cli

    parser = argparse.ArgumentParser()
    add_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["campaign", "--list"])
    assert args.func(args) == 0
    assert "contact-grid" in capsys.readouterr().out
    args = parser.parse_args(["campaign-report", str(process_campaign[0]), "--out",
                              str(tmp_path / "r"), "--metric", "enclosed", "--bins", "2"])
    assert args.func(args) == 0
    assert "figure:" in capsys.readouterr().out
    campaign = tmp_path / "tiny.toml"
    campaign.write_text('name = "tiny"\nscenario = "capture"\n[overrides]\nduration = 0.01\n'
                        '[[parameters]]\nkey = "contact.normal"\nvalues = ["linear"]\n')
    args = parser.parse_args(["campaign", str(campaign), "--out", str(tmp_path / "t"),
                              "--executor", "serial", "-q"])
    assert args.func(args) == 0
    assert "1 of 1 runs done" in capsys.readouterr().out

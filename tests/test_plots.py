"""Figures of the paper (tethernet.plots): every figure writes a PNG, node numbers and names
are checked, defaults follow the paper's figures, and large arrays are never loaded whole."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import tethernet
from tethernet import plots
from tethernet.cli import main
from tethernet.model.net import central_node
from tethernet.plots.common import node_indices, read_nodes, tangent_bases, time_slice
from tethernet.plots.deployment import default_groups
from tethernet.plots.snapshots import default_times

pytestmark = pytest.mark.slow  # figures of whole runs

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FIRST_CONTACT = 1.8225  # s, capture first contact (docs/model.md §13: about 1.8 s)


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    return tethernet.run("deployment", overrides={"duration": 0.4},
                         out=tmp_path_factory.mktemp("dep"))


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    # up to node 15's first two impacts; fine samples around the first (0.13 ms) impact
    return tethernet.run("capture", overrides={
        "duration": 1.95, "output.interval": 0.002,
        "output.windows": [[1.8215, 1.8235, 1e-5]]}, out=tmp_path_factory.mktemp("cap"))


class Guarded(tethernet.Results):
    """Results that refuse to load any full sample array but ``time``."""

    def __getattr__(self, name):
        if name in self.__dict__.get("sample_names", ()) and name != "time":
            raise AssertionError(f"full array {name} loaded")
        return super().__getattr__(name)


def assert_png(path):
    assert path.is_file() and path.stat().st_size > 5000
    assert path.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize("name", sorted(set(plots.FIGURES) - set(plots.LINE_FIGURES)))
def test_every_figure_writes_a_png_from_partial_reads(capture, tmp_path, name):
    path = plots.make_figure(name, Guarded(capture.path), tmp_path / "sub" / f"{name}.png")
    assert path == tmp_path / "sub" / f"{name}.png"
    assert_png(path)


def test_figure_names_match_the_paper():
    assert set(plots.FIGURES) == {"snapshots", "symmetric-groups", "thread-force",
                                  "contact-forces", "impact-zoom", "contact-count",
                                  "friction", "energy", "lines"}


def test_the_lines_figure(capture, tmp_path):
    """A run with a drawstring (here with pulley friction: its segments' tensions too) and a
    tether gets the lines' figure among its standard ones, drawn from partial reads; a run
    without lines is refused with the reason."""
    r = tethernet.run("capture-tow", overrides={"duration": 0.3, "output.interval": 0.01,
                                                "closing.pulley_friction": 0.2},
                      out=tmp_path / "tow")
    assert r.line_tension.shape == (len(r.time), 4)
    assert_png(plots.make_figure("lines", Guarded(r.path), tmp_path / "lines.png",
                                 window=(0.0, 0.2)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = plots.standard_figures(r, tmp_path / "std")
    assert [p.name for p in paths] == ["snapshots.png", "contact-count.png", "energy.png",
                                       "lines.png"]
    with pytest.raises(ValueError, match="no lines to show"):
        plots.make_figure("lines", capture, tmp_path / "x.png")


def test_standard_figures(deployment, capture, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dep = plots.standard_figures(deployment, tmp_path / "dep")
        cap = plots.standard_figures(capture, tmp_path / "cap")
    assert [p.name for p in dep] == ["snapshots.png", "symmetric-groups.png",
                                     "thread-force.png"]
    assert [p.name for p in cap] == ["snapshots.png", "contact-count.png", "energy.png"]
    for p in dep + cap:
        assert_png(p)


@pytest.mark.parametrize("scenario", ["deployment", "capture"])
def test_standard_figures_of_a_very_short_run(scenario, tmp_path):
    r = tethernet.run(scenario, overrides={"duration": 0.002, "output.interval": 0.001},
                      out=tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paths = plots.standard_figures(r, tmp_path)
    assert len(paths) == 3
    for p in paths:
        assert_png(p)


def test_overlays_and_options(capture, tmp_path):
    other = [("same run", capture)]
    assert_png(plots.make_figure("snapshots", capture, tmp_path / "a.png", other=capture,
                                 times=[0.0, 1.9], nodes=[15, 37]))
    assert_png(plots.make_figure("impact-zoom", capture, tmp_path / "b.png", others=other,
                                 impacts=2, nodes=[15, 16]))
    assert_png(plots.make_figure("contact-forces", capture, tmp_path / "c.png",
                                 nodes=[15, 9], others=other, window=(1.8, 1.95)))
    assert_png(plots.make_figure("friction", capture, tmp_path / "d.png",
                                 window=(1.85, 1.95)))
    assert_png(plots.make_figure("symmetric-groups", capture, tmp_path / "e.png",
                                 nodes=[8, 11, 26, 29], window=(0.0, 1.0)))


def test_unknown_figure_name_lists_the_allowed_names(capture, tmp_path):
    with pytest.raises(ValueError, match="allowed: contact-count, contact-forces"):
        plots.make_figure("fig7", capture, tmp_path / "x.png")


@pytest.mark.parametrize("name", ["symmetric-groups", "thread-force", "contact-forces",
                                  "impact-zoom", "friction", "snapshots"])
@pytest.mark.parametrize("bad", [[0], [41], [-3], [1.5], ["15"], []])
def test_bad_node_numbers(capture, tmp_path, name, bad):
    with pytest.raises(ValueError, match="1 to 40|no node numbers"):
        plots.make_figure(name, capture, tmp_path / "x.png", nodes=bad)
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("name, nodes, kw, match", [
    ("friction", [15, 16], {}, "one node"),
    ("energy", [15], {}, "no nodes"),
    ("lines", [15], {}, "no nodes"),
    ("contact-count", [15], {}, "no nodes"),
    ("impact-zoom", [37], {}, "never touches"),  # corner mass: no contact before 1.95 s
    ("friction", [37], {}, "never touches"),
    ("thread-force", None, {"window": (3.0, 4.0)}, "no samples"),
    ("snapshots", None, {"times": [5.0]}, "outside the run"),
    ("impact-zoom", None, {"impacts": 0}, "impacts must be"),
])
def test_figure_errors(capture, tmp_path, name, nodes, kw, match):
    with pytest.raises(ValueError, match=match):
        plots.make_figure(name, capture, tmp_path / "x.png", nodes=nodes, **kw)


@pytest.mark.parametrize("name", ["contact-forces", "impact-zoom", "friction"])
def test_contact_figures_need_debris(deployment, tmp_path, name):
    with pytest.raises(ValueError, match="no debris"):
        plots.make_figure(name, deployment, tmp_path / "x.png")


def test_paper_defaults():
    assert [[k + 1 for k in g] for g in default_groups(6)] == [[1, 6, 31, 36], [8, 11, 26, 29]]
    assert [[k + 1 for k in g] for g in default_groups(11)] == [[1, 11, 111, 121],
                                                                [13, 21, 101, 109]]
    assert central_node(6) + 1 == 15
    assert default_times(2.5) == [0.0, 1.0, 2.0, 2.5]  # Fig. 5
    assert default_times(8.0) == [0.0, 2.0, 4.0, 6.0, 8.0]  # Fig. 8
    assert default_times(0.0) == [0.0]


def test_node_numbers_are_one_based(capture):
    assert node_indices(capture, [1, 15, 40]) == [0, 14, 39]
    assert node_indices(capture, np.int64(37)) == [36]
    full = capture.node_position
    rows = time_slice(capture.time, 1.0, 1.1)
    got = read_nodes(capture, "node_position", [22, 3, 15, 3], rows)
    np.testing.assert_array_equal(got, full[rows][:, [22, 3, 15, 3]])


def test_tangent_basis_matches_the_stored_contact_force_components(capture):
    k = 14  # node 15, on the top face
    rows = time_slice(capture.time, 1.8, 1.95)
    state = capture.read("friction_state", (rows, k))
    touching = state >= 0
    assert touching.sum() > 10
    ft = capture.read("friction_force", (rows, k))[touching]
    cf = capture.read("contact_force", (rows, k))[touching]
    n, t1, t2 = tangent_bases(capture, capture.read("node_position", (rows, k))[touching], k, 0)
    np.testing.assert_allclose(n, np.tile([0.0, 0.0, 1.0], (len(n), 1)), atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", ft, t1), cf[:, 1], atol=1e-9)
    np.testing.assert_allclose(np.einsum("ij,ij->i", ft, t2), cf[:, 2], atol=1e-9)


def test_impact_window_is_resolved(capture):
    ev = capture.contact_events
    first = np.flatnonzero(ev["body_a"] == 15)[0]
    assert ev["onset_s"][first] == pytest.approx(FIRST_CONTACT, abs=2e-3)
    rows = time_slice(capture.time, ev["onset_s"][first], ev["end_s"][first])
    assert rows.stop - rows.start >= 5  # the output window samples the 0.1 ms impact


def test_cli_plot(capture, tmp_path, capsys):
    out = tmp_path / "tf.png"
    assert main(["plot", str(capture.path), "--figure", "thread-force", "--nodes", "37,1",
                 "--out", str(out)]) == 0
    assert_png(out)
    assert main(["plot", str(capture.path), "--figure", "thread-force", "--nodes", "99",
                 "--out", str(out)]) == 2
    assert "1 to 40" in capsys.readouterr().err

"""Seeing a run: ``tethernet animate``, ``view`` and ``export`` (tethernet.views).

One short capture (1.9 s, no friction, samples every 0.05 s plus the scenario's fine window
at first contact) is run once for the module; every command is run on it. The HTML viewer is
opened in a real headless Chromium (Debian's ``chromium``) with name resolution off; those
tests are skipped where /usr/bin/chromium is missing.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import tethernet
from tethernet.model.net import chain_topology, thread_topology
from tethernet.views import NetAnimation, animate, export_mat, export_vtk
from tethernet.views._common import FrameReader, pick_rows
from tethernet.views.cli import add_cli
from tethernet.views.viewer import build_figure, frame_rows, shown_net

pytestmark = pytest.mark.slow  # movies, the viewer and exports of whole runs

CHROMIUM = os.environ.get("TETHERNET_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("views-capture")
    return tethernet.run("capture", overrides={"duration": 1.9, "contact.friction": "none",
                                               "output.interval": 0.05}, out=out)


@pytest.fixture(scope="module")
def cli():
    parser = argparse.ArgumentParser(prog="tethernet")
    add_cli(parser.add_subparsers(dest="command", required=True))

    def call(*argv):
        args = parser.parse_args([str(a) for a in argv])
        assert args.func(args) == 0
    return call


# ---------------------------------------------------------------- frame choice


def test_pick_rows_follows_speed_and_fps():
    time = np.round(np.arange(0, 2.0001, 0.01), 10)
    rows, speed = pick_rows(time, fps=10, speed=0.5)
    assert speed == 0.5
    # frame k shows t = 0.05 k s (0.5 simulated s per wall s at 10 frames per s)
    np.testing.assert_allclose(time[rows], np.arange(41) * 0.05, atol=1e-9)
    # slow motion past the output interval repeats samples, keeping the time scale
    rows, _ = pick_rows(time, fps=10, speed=0.02)
    assert len(rows) == 1001 and rows[-1] == 200 and np.all(np.diff(rows) >= 0)
    # default: real time, sped up to fit max_frames; the last sample always shown
    rows, speed = pick_rows(time, fps=20)
    assert speed == 1.0 and len(rows) == 41
    rows, speed = pick_rows(time, fps=20, max_frames=11)
    assert len(rows) == 11 and speed == pytest.approx(4.0) and rows[-1] == 200
    with pytest.raises(ValueError):
        pick_rows(time, fps=10, speed=-1)


def test_frame_rows_cap_and_uneven_samples():
    # a fine window in the middle must not eat the frames: they are even in time
    time = np.concatenate([np.arange(0, 1, 0.01), np.arange(1, 1.01, 1e-5),
                           np.arange(1.01, 2.0001, 0.01)])
    rows = frame_rows(time, 50)
    assert len(rows) <= 50 and rows[0] == 0 and rows[-1] == len(time) - 1
    assert np.max(np.diff(time[rows])) <= 2 / 49 + 0.01 + 1e-9  # even step + one sample
    assert len(frame_rows(time[:30], 50)) == 30


def test_big_nets_are_drawn_on_a_coarser_grid():
    ns = 9
    ti, tj = thread_topology(ns)
    fake = SimpleNamespace(net={"thread_i": ti + 1, "thread_j": tj + 1, "nodes_per_side": ns,
                                "node_mass": np.ones(ns * ns + 4)})
    full = shown_net(fake, max_side=9)
    assert full.stride == 1 and len(full.a) == len(ti)
    coarse = shown_net(fake, max_side=5)  # every 2nd row and column: 5 x 5 nodes
    assert coarse.stride == 2 and len(coarse.net_nodes) == 25
    assert len(coarse.a) == 2 * 5 * 4 + 4
    tension = np.arange(len(ti), dtype=float)
    seg = coarse.tension(tension)
    # segment 0 joins nodes 1 and 3 along the first row: threads 1-2 and 2-3
    p12 = int(np.flatnonzero((ti == 0) & (tj == 1))[0])
    p23 = int(np.flatnonzero((ti == 1) & (tj == 2))[0])
    assert (coarse.a[0], coarse.b[0]) == (0, 2) and seg[0] == max(p12, p23)
    assert np.all(seg[-4:] == tension[-4:])  # corner threads kept as they are


def test_a_chained_nets_coarse_grid_stands_for_every_segment():
    """A net of 9 x 9 nodes whose threads are chains of 2 segments, drawn on a 5 x 5 grid: each
    drawn segment stands for the 2 segments of each of its 2 threads, the corner threads for
    their own 2, and only the four corner masses (not the interior nodes after them) are drawn
    as corner masses."""
    ns, n = 9, 2
    paper_i, paper_j = thread_topology(ns)
    ti, tj, _ = chain_topology(paper_i, paper_j, ns * ns + 4, n)
    total = ns * ns + 4 + len(paper_i) * (n - 1)
    fake = SimpleNamespace(net={"thread_i": ti + 1, "thread_j": tj + 1, "nodes_per_side": ns,
                                "node_mass": np.ones(total), "thread_segments": n})
    full = shown_net(fake, max_side=9)
    assert list(full.corners) == [81, 82, 83, 84] and len(full.net_nodes) == total - 4
    coarse = shown_net(fake, max_side=5)
    tension = np.arange(len(ti), dtype=float)
    seg = coarse.tension(tension)
    p12 = int(np.flatnonzero((paper_i == 0) & (paper_j == 1))[0])
    p23 = int(np.flatnonzero((paper_i == 1) & (paper_j == 2))[0])
    assert (coarse.a[0], coarse.b[0]) == (0, 2)
    assert seg[0] == max(n * p12 + 1, n * p23 + 1)  # the last segment of the later thread
    assert np.all(seg[-4:] == tension[n * len(paper_i) - 4 * n + 1::n])


def test_views_of_a_chained_net_on_a_tether(tmp_path):
    """A deployment whose threads are chains of 2, on a bridle and tether to a chaser: the
    movie draws the four corner masses alone as corner masses, the VTK export flags just
    them, and the viewer's figure builds."""
    r = tethernet.run("deployment", overrides={
        "duration": 0.3, "output.interval": 0.05, "net.thread_segments": 2,
        "tether.enabled": True, "tether.attach": "bridle", "tether.length": 6.0,
        "tether.segments": 3, "tether.bridle_length": 6.0}, out=tmp_path / "run")
    anim = NetAnimation(r, [0, len(r.time) - 1], dpi=40)
    anim.draw(1)
    x, _, _ = anim.corners.get_data_3d()
    assert len(x) == 4
    np.testing.assert_allclose(x, r.read("node_position", len(r.time) - 1)[36:40, 0])
    pvd = export_vtk(r, tmp_path / "vtk")
    import meshio

    first = sorted((tmp_path / "vtk" / "net").glob("*.vtu"))[0]
    flags = meshio.read(first).point_data["corner_mass"]
    assert pvd.exists() and np.flatnonzero(flags).tolist() == [36, 37, 38, 39]
    figure, times, rows = build_figure(r)
    assert len(rows) == len(r.time)


# ---------------------------------------------------------------- animation


def test_first_frame_shows_the_initial_state(run):
    last = len(run.time) - 1
    anim = NetAnimation(run, [0, last // 2, last], dpi=40)
    anim.draw(0)
    d0 = anim.frame_data()
    np.testing.assert_allclose(d0["node_position"], run.read("node_position", 0), rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(d0["tension"], run.read("thread_tension", 0), atol=1e-12)
    assert d0["time"] == 0.0 and "t =   0.000 s" in d0["caption"]
    img0 = anim.render()
    anim.draw(2)
    d2 = anim.frame_data()
    np.testing.assert_allclose(d2["node_position"], run.read("node_position", last),
                               atol=1e-12)
    assert np.max(np.abs(d2["node_position"] - d0["node_position"])) > 0.5
    assert d2["events"][0].startswith("first contact")
    img2 = anim.render()
    assert img0.shape == img2.shape and np.count_nonzero(np.any(img0 != img2, axis=-1)) > 1000


@pytest.mark.parametrize("moving", [False, True])
def test_a_frame_drawn_over_the_saved_background_is_a_full_draw(run, tmp_path, moving):
    """``render`` draws only the net, the debris and the caption over the pixels it saved at
    the first frame, in the order of the 3-D axes' own draw: every pixel as a full draw of the
    figure, at every frame, for a fixed and for a moving (tumbling) body, in two views."""
    if moving:
        run = tethernet.run("capture-tumbling", overrides={"duration": 1.95,
                                                           "output.interval": 0.05},
                            out=tmp_path / "tumbling")
    rows = np.linspace(0, len(run.time) - 1, 4).astype(int)
    for view in ("iso", "side"):
        blitted, full = (NetAnimation(run, rows, view=view, dpi=40) for _ in range(2))
        assert blitted.moving == moving
        for i in range(len(rows)):
            blitted.draw(i)
            full.draw(i)
            full.fig.canvas.draw()
            np.testing.assert_array_equal(blitted.render(),
                                          np.asarray(full.fig.canvas.buffer_rgba()))


def test_frame_reader_reads_blocks_of_rows(run, monkeypatch):
    calls = []
    read = run.read

    def spy(name, index):
        calls.append((name, index))
        return read(name, index)

    monkeypatch.setattr(run, "read", spy)
    rows = np.arange(0, len(run.time), 3)
    reader = FrameReader(run, rows, ("node_position",), block=8)
    for r in rows:
        np.testing.assert_array_equal(reader(r)["node_position"], read("node_position", r))
    assert len(calls) == -(-len(rows) // 8)  # one read per block of 8 shown rows


def test_animate_gif(run, tmp_path):
    from PIL import Image

    out = animate(run, tmp_path / "capture.gif", fps=4, speed=1.0, dpi=40)
    assert out.read_bytes()[:6] == b"GIF89a"
    rows, _ = pick_rows(run.time, 4, 1.0)
    with Image.open(out) as im:
        assert im.n_frames == len(rows)
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        final = np.asarray(im.convert("RGB"))
    assert np.count_nonzero(np.any(first != final, axis=-1)) > 500


def test_animate_mp4(run, tmp_path, cli):
    import imageio_ffmpeg

    out = tmp_path / "capture.mp4"
    cli("animate", run.path, "--out", out, "--fps", 5, "--speed", 0.5, "--view", "side",
        "--dpi", 40)
    data = out.read_bytes()
    assert len(data) > 1000 and data[4:8] == b"ftyp"
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == len(pick_rows(run.time, 5, 0.5)[0])


def test_animate_rejects_unknown_formats(run, tmp_path):
    with pytest.raises(ValueError, match=".mp4 or .gif"):
        animate(run, tmp_path / "capture.avi")
    with pytest.raises(ValueError, match="view"):
        NetAnimation(run, [0], view="front")


# ---------------------------------------------------------------- HTML viewer


@pytest.fixture(scope="module")
def html(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("views-html") / "run.html"
    parser = argparse.ArgumentParser()
    add_cli(parser.add_subparsers())
    args = parser.parse_args(["view", str(run.path), "--out", str(out)])
    assert args.func(args) == 0
    return out


def test_view_is_one_self_contained_file(run, html):
    text = html.read_text()
    assert text.lstrip().lower().startswith(("<!doctype html", "<html"))
    assert "</html>" in text and len(text) > 1_000_000
    assert "<script src=" not in text.replace(" ", "")  # plotly.js inlined, nothing fetched
    assert "tethernetView" in text and "Plotly.addFrames" in text
    fig, _, rows = build_figure(run, max_frames=12)
    assert len(fig.frames) == len(rows) <= 12 and rows[0] == 0
    assert rows[-1] == len(run.time) - 1
    nodes = fig.frames[0].data[1]  # net nodes of the first frame
    p0 = run.read("node_position", 0)
    np.testing.assert_allclose(np.c_[nodes.x, nodes.y, nodes.z], p0[:36], atol=1e-6)
    names = [t.name for t in fig.data]
    assert names[0].startswith("debris") and fig.data[0].type == "mesh3d"


def _screenshot(url: str, png: Path, profile: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
         "--host-resolver-rules=MAP * ~NOTFOUND",  # network off: no name resolves
         "--hide-scrollbars", "--window-size=1000,800", "--virtual-time-budget=4000",
         f"--screenshot={png}", url],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _net_pixels(img: np.ndarray) -> int:
    """Pixels of the plot area (left of the colour bar) in a colour of the tension scale:
    saturated, and near some viridis colour; grey text, the grey debris and the pale
    background do not count."""
    from matplotlib import colormaps

    area = img[90:720, 60:860, :3].reshape(-1, 3).astype(int)
    colours, counts = np.unique(area, axis=0, return_counts=True)
    ref = (colormaps["viridis"](np.linspace(0, 1, 64))[:, :3] * 255).astype(int)
    sat = colours.max(-1) - colours.min(-1) > 50
    dist = np.min(np.abs(colours[:, None, :] - ref[None]).sum(-1), axis=-1)
    return int(counts[sat & (dist < 45)].sum())


@pytest.mark.skipif(not Path(CHROMIUM).exists(),
                    reason=f"no Chromium at {CHROMIUM} (apt-get install chromium)")
def test_view_in_headless_chromium(html, tmp_path):
    from PIL import Image

    url = html.resolve().as_uri()
    shots = {"first": tmp_path / "first.png", "last": tmp_path / "last.png"}
    # one after the other: two at once are slower on a two-core machine
    for (name, png), fragment in zip(shots.items(), ("frame=0", "t=1.9")):
        assert _screenshot(f"{url}#{fragment}", png, tmp_path / name).wait(timeout=120) == 0
    imgs = {k: np.asarray(Image.open(v).convert("RGB")) for k, v in shots.items()}
    for k, img in imgs.items():
        assert img.shape == (800, 1000, 3)
        background = np.all(img > 225, axis=-1)
        assert np.count_nonzero(~background) > 20_000, f"{k}: page looks blank"
        assert _net_pixels(img) > 300, f"{k}: no net in the tension colours"
    # the slider moved the net: the plot area differs between the two frames
    diff = np.any(np.abs(imgs["first"].astype(int) - imgs["last"]) > 30, axis=-1)
    assert np.count_nonzero(diff[150:700, 100:850]) > 2000


# ---------------------------------------------------------------- exports


def test_export_vtk_time_series(run, tmp_path, cli):
    import meshio

    cli("export", run.path, "--format", "vtk", "--out", tmp_path / "pv")
    pvd = tmp_path / "pv" / "capture.pvd"
    sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    net = [s for s in sets if s.get("part") == "0"]
    debris = [s for s in sets if s.get("part") == "1"]
    time = run.time
    assert len(net) == len(time) == len(debris)
    np.testing.assert_allclose([float(s.get("timestep")) for s in net], time)
    n_nodes, n_threads = len(run.net["node_mass"]), len(run.net["thread_i"])
    for row in (0, len(time) // 2, len(time) - 1):
        mesh = meshio.read(pvd.parent / net[row].get("file"))
        assert len(mesh.points) == n_nodes
        assert [c.type for c in mesh.cells] == ["line"] and len(mesh.cells[0].data) == n_threads
        np.testing.assert_array_equal(mesh.cells[0].data[:, 0], run.net["thread_i"] - 1)
        np.testing.assert_allclose(mesh.points, run.read("node_position", row))
        np.testing.assert_allclose(mesh.cell_data["tension"][0],
                                   run.read("thread_tension", row))
        np.testing.assert_allclose(mesh.point_data["velocity"], run.read("node_velocity", row))
        np.testing.assert_allclose(mesh.point_data["contact_force"],
                                   run.read("contact_force", row))
        np.testing.assert_allclose(mesh.point_data["mass"], run.net["node_mass"])
    assert np.any(meshio.read(pvd.parent / net[-1].get("file"))
                  .cell_data["tension"][0] > 0)
    body = meshio.read(pvd.parent / "debris.vtu")
    assert body.cells[0].type == "triangle" and len(body.cells[0].data) > 40
    c = run.scenario.debris[0]
    r = np.hypot(body.points[:, 0] - c.center[0], body.points[:, 1] - c.center[1])
    assert np.all(r <= c.radius + 1e-9) and np.isclose(r.max(), c.radius)


def test_export_opens_in_vtk(run, tmp_path):
    """The files open with VTK's own reader (what ParaView uses); needs the vtk wheel."""
    vtk = pytest.importorskip("vtk", reason="the vtk package is not installed (optional)")
    from vtk.util.numpy_support import vtk_to_numpy

    pvd = export_vtk(run, tmp_path, every=10)
    row = 10
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(tmp_path / "net" / f"net_{row:06d}.vtu"))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == len(run.net["node_mass"])
    assert grid.GetNumberOfCells() == len(run.net["thread_i"])
    assert grid.GetCellType(0) == vtk.VTK_LINE
    np.testing.assert_allclose(vtk_to_numpy(grid.GetCellData().GetArray("tension")),
                               run.read("thread_tension", row))
    assert pvd.exists()


def test_export_vtk_every(run, tmp_path):
    pvd = export_vtk(run, tmp_path, every=7)
    sets = [s for s in ET.parse(pvd).getroot().iter("DataSet") if s.get("part") == "0"]
    assert len(sets) == len(range(0, len(run.time), 7))
    assert len(list((tmp_path / "net").glob("*.vtu"))) == len(sets)


def test_export_mat(run, tmp_path, cli):
    from scipy.io import loadmat

    cli("export", run.path, "--format", "mat", "--out", tmp_path)
    m = loadmat(tmp_path / "capture.mat", simplify_cells=True)
    np.testing.assert_array_equal(m["time"], run.time)
    for name in ("node_position", "node_velocity", "thread_tension", "contact_force",
                 "energy"):
        np.testing.assert_array_equal(m[name], getattr(run, name))
    assert m["units"]["node_position"] == "m" and m["units"]["thread_tension"] == "N"
    assert m["units"]["net"]["node_mass"] == "kg"
    np.testing.assert_array_equal(m["net"]["thread_i"], run.net["thread_i"])
    assert m["events"]["first_contact"] == pytest.approx(run.events["first_contact"])
    assert np.isnan(m["events"]["closure"]) == (run.events["closure"] is None)
    assert "capture" in m["scenario"]
    sub = export_mat(run, tmp_path / "sub.mat", every=4)
    np.testing.assert_array_equal(loadmat(sub, simplify_cells=True)["time"], run.time[::4])


def test_runs_that_record_few_datasets(tmp_path):
    """``output.record`` may leave datasets out: positions alone are enough to show a run
    (slack colours, no contacts); without positions the commands say what is missing."""
    few = tethernet.run("capture", overrides={"duration": 0.2, "output.interval": 0.05,
                                              "output.record": ["node_position"]},
                        out=tmp_path / "few")
    assert "thread_tension" not in few.sample_names
    assert animate(few, tmp_path / "few.gif", fps=10, speed=1.0, dpi=30).stat().st_size > 0
    fig, _, rows = build_figure(few)
    assert len(fig.frames) == len(rows)
    pvd = export_vtk(few, tmp_path / "pv")
    assert len(list((pvd.parent / "net").glob("*.vtu"))) == len(few.time)
    export_mat(few, tmp_path / "few.mat")
    none = tethernet.run("capture", overrides={"duration": 0.1, "output.record": ["energy"]},
                         out=tmp_path / "none")
    for make in (lambda: NetAnimation(none, [0]), lambda: build_figure(none),
                 lambda: export_vtk(none, tmp_path / "pv2")):
        with pytest.raises(ValueError, match="node_position"):
            make()


def test_commands_are_registered():
    parser = argparse.ArgumentParser(prog="tethernet")
    add_cli(parser.add_subparsers(dest="command", required=True))
    for argv in (["animate", "r.h5"], ["view", "r.h5"], ["export", "r.h5", "--format", "mat"]):
        assert callable(parser.parse_args(argv).func)
    with pytest.raises(SystemExit):
        parser.parse_args(["export", "r.h5", "--format", "stl"])

"""Checks of a run against the machine, before any work: the memory its net and samples need
and the disk its results file needs, and the semi-implicit step against the threads'
stability bound. Each refuses with a :class:`ScenarioError` naming the figure and the setting
to change, so no setting makes a run hang, get killed for memory or report garbage."""

from __future__ import annotations

import math
import os
from pathlib import Path

from .model.net import highest_natural_frequency_bound
from .model.scenario import Scenario, ScenarioError
from .results import DEBRIS_CONTACT_FIELDS, recorded

#: bytes per node while a model is built and run (the net, the contact memory, the stepper's
#: stages; the peak measured building a 41-per-side capture was 7.1 kB per node)
NODE_BYTES = 8192
#: bytes per sample time while the stop times are built (np.arange, unique, isin)
STOP_BYTES = 64
#: bytes of one sample of each dataset: (fixed, per node, per thread)
SAMPLE_BYTES = {
    "time": (8, 0, 0), "node_position": (0, 24, 0), "node_velocity": (0, 24, 0),
    "thread_tension": (0, 0, 8), "node_thread_force": (0, 8, 0),
    "node_thread_force_peak": (0, 8, 0), "contact_force": (0, 24, 0),
    "friction_state": (0, 1, 0), "friction_limit": (0, 8, 0),
    "tangential_velocity": (0, 24, 0), "friction_force": (0, 24, 0), "energy": (56, 0, 0),
    "momentum": (24, 0, 0), "contact_count": (16, 0, 0), "line_state": (24, 0, 0),  # a line
    "line_tension": (8, 0, 0)}  # a segment of a drawstring with pulley friction


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def sample_count(s: Scenario) -> float:
    """Samples the run writes (a float: absurd settings give absurd counts, not an error)."""
    count = math.floor(s.duration / s.output.interval) + 2
    for t0, t1, dt in s.output.windows:
        count += max(0.0, math.floor((min(t1, s.duration) - t0) / dt) + 1)
    return float(count)


def available_memory() -> int:
    """Bytes of memory available to a new allocation (``MemAvailable`` of /proc/meminfo)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _free_disk(folder: Path) -> int:
    """Free bytes on the disk that holds (or will hold) ``folder``."""
    folder = Path(folder).absolute()
    while not folder.exists():
        folder = folder.parent
    st = os.statvfs(folder)
    return st.f_bavail * st.f_frsize


def check_resources(s: Scenario, out: Path) -> None:
    """Refuse a run whose net, stop times and sample buffer do not fit the memory, or whose
    samples (uncompressed) do not fit the free disk at ``out``."""
    ns = s.net.nodes_per_side
    nodes, threads = s.net.sizes()
    # line_state: per line, the drawstring's and the tether's winch
    lines = s.closing.enabled + s.tether.enabled
    c = s.closing
    segments = (len(c.nodes) or 4) if c.enabled and c.pulley_friction > 0.0 else 0
    table = {**SAMPLE_BYTES, "line_state": tuple(b * lines for b in SAMPLE_BYTES["line_state"]),
             "line_tension": tuple(b * segments for b in SAMPLE_BYTES["line_tension"])}

    def row_bytes(names) -> int:
        return sum(fixed + nodes * per_node + threads * per_thread
                   for fixed, per_node, per_thread in (table[n] for n in names))

    samples = sample_count(s)
    # the buffer holds every dataset; automatic chunks (0: at most 16 MB, see
    # runner.sample_rows) are left out
    buffer_rows = s.output.chunk_samples
    memory = {
        f"net.nodes_per_side = {ns}" + (
            f" gives {nodes} nodes: lower it" if s.net.thread_segments == 1 else
            f" and net.thread_segments = {s.net.thread_segments} give {nodes} nodes: lower "
            "them"): nodes * NODE_BYTES,
        f"duration = {s.duration:g} s with output.interval = {s.output.interval:g} s gives "
        f"{samples:.4g} samples: shorten duration or raise output.interval":
            samples * STOP_BYTES,
        f"output.chunk_samples = {s.output.chunk_samples} buffers that many samples: lower it "
        "(0: automatic)": buffer_rows * row_bytes(SAMPLE_BYTES)}
    available = available_memory()
    if sum(memory.values()) > available:
        raise ScenarioError(f"the run needs about {_gb(sum(memory.values()))} of memory, more "
                            f"than the {_gb(available)} available: "
                            f"{max(memory, key=memory.get)}")
    row = row_bytes(name for name in SAMPLE_BYTES if recorded(s, name)
                    and (s.debris or name not in DEBRIS_CONTACT_FIELDS))
    free = _free_disk(out)
    if samples * row > free:
        raise ScenarioError(f"the run's samples need about {_gb(samples * row)} on disk "
                            f"({samples:.4g} samples of {row} bytes), more than the "
                            f"{_gb(free)} free at {out}: raise output.interval, record fewer "
                            "datasets (output.record) or shorten duration")


def check_time_step(s: Scenario, net) -> None:
    """Refuse an ``integrator.semi_implicit.time_step`` beyond the threads' stability bound
    ``2 / omega_max``, and an actuated winch whose time constant, or a drawstring's pulleys
    whose slip time, is at most half the step (Heun's bound, ``h < 2 tau``): the results would
    be garbage, not a failure."""
    if s.integrator.method != "semi-implicit":
        return
    omega = highest_natural_frequency_bound(net)
    h = s.integrator.time_step if s.integrator.time_step is not None else (
        1.0 / omega if omega > 0.0 else math.inf)
    for where, a, on in (("closing.actuator", s.closing.actuator, s.closing.enabled),
                         ("tether.winch_actuator", s.tether.winch_actuator, s.tether.enabled)):
        if on and a.actuated() and math.isfinite(h) and a.time_constant <= h / 2.0:
            raise ScenarioError(f"{where}.time_constant = {a.time_constant:g} s is not allowed "
                                f"with integrator.method = 'semi-implicit' at its step {h:.4g} "
                                f"s: expected more than half the step, {h / 2.0:.4g} s")
    c = s.closing
    if c.enabled and c.pulley_friction > 0.0 and math.isfinite(h) and c.slip_time <= h / 2.0:
        raise ScenarioError(f"closing.slip_time = {c.slip_time:g} s is not allowed with "
                            f"integrator.method = 'semi-implicit' at its step {h:.4g} s: "
                            f"expected more than half the step, {h / 2.0:.4g} s")
    if s.integrator.time_step is None:
        return
    if omega > 0.0 and s.integrator.time_step > 2.0 / omega:
        raise ScenarioError(f"integrator.semi_implicit.time_step = {s.integrator.time_step:g} s "
                            f"is beyond the semi-implicit stability bound 2 / omega_max = "
                            f"{2.0 / omega:.4g} s of the threads: use at most that, or leave "
                            f"it unset for 1 / omega_max = {1.0 / omega:.4g} s")

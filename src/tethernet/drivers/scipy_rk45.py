"""``integrator.method = "scipy"``: the compiled right-hand side under scipy's RK45.

A cross-check of the compiled Dormand-Prince stepper (``kernels/steppers/dopri5.py``) with an
independent integrator. It integrates the same ``f(t, y)`` (:func:`tethernet.kernels.rhs.rhs`)
with :class:`scipy.integrate.RK45` (also Dormand-Prince 5(4)), the scenario's ``rtol`` and the
per-component absolute tolerances ``model.atol``, and writes the same results file.

Differences from ``dopri5`` (documented, not silent):

* **Norm.** scipy always uses the RMS norm of the scaled error; ``integrator.dopri5.norm`` (``max``
  by default, as in ``ode45``) is ignored, so at the same tolerances scipy takes fewer,
  larger steps.
* **Samples** are read from scipy's dense output (the step's interpolant) instead of landing a
  step on each sample time. The solver is restarted at force-law breakpoints (the non-sample
  stop times of applied forces), so no step crosses a discontinuity of the applied forces.
* **No contact.** Contact memory (onset, slip resets, the event log) changes only between
  accepted steps and needs the compiled stepper: runs with debris or self-contact are refused.
* ``max_displacement_fraction`` and ``min_step`` do not apply (scipy has its own minimum step);
  ``max_step`` does.
* ``steps_rejected`` is derived from scipy's evaluation count: each attempted RK45 step costs
  ``RK45.n_stages`` (6) evaluations (first-same-as-last), so the rejections of one call to
  ``step()`` are ``evaluations / 6 - 1``. ``rhs_evaluations`` is scipy's ``nfev`` (plus none
  for the samples, which are counted apart as in the compiled runner).
* ``node_thread_force_peak`` is held over the accepted steps that end in a sample's interval
  (plus the sample itself); a step that straddles a sample time counts for the next sample.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.integrate import RK45

from ..kernels import layout, threads
from ..kernels.refs import reference
from ..kernels.steppers import drive
from ..model.system import Model
from ..results import Results
from .buffers import (model_switches, new_memory_and_work, new_samples, new_stepper,
                      new_writer, sample_rows)
from .output import close_run, final_attrs, flush_samples, marked_failed_if_interrupted


def run_scipy(model: Model, path: str | Path, progress=None, raise_on_failure: bool = True,
              compile_progress=None) -> Results:
    """Integrate ``model`` with scipy's RK45 into ``path`` (a ``results.h5``).

    ``progress`` is called with the time of each sample; with ``raise_on_failure`` a failed
    integration raises :class:`tethernet.drivers.output.IntegrationError` (the file is kept,
    marked ``failed``). ``compile_progress`` is not called: the right-hand side compiles on
    first use. A run with contact is refused when the scenario is validated: the
    contact memory needs the compiled stepper."""
    system = model.system
    s = model.scenario
    mem, work = new_memory_and_work(model, 16)
    st = new_stepper(model)
    rows = sample_rows(model)
    smp = new_samples(model, rows)
    path = Path(path)
    writer = new_writer(model, path)
    writer.set_attrs(compile_time_s=0.0, integrator_note=(
        "scipy.integrate.RK45 with scipy's RMS error norm (integrator.dopri5.norm ignored); samples "
        "from dense output"))

    _, split, parallel, extended, shaped = model_switches(model)
    refs = tuple(map(reference, (system, mem, work, st, smp)))

    def fun(t, y):
        dydt = np.empty_like(y)
        drive.evaluate(t, y, dydt, *refs[:3], split, parallel, extended, shaped)
        return dydt

    def flush():
        flush_samples(model, writer, st, mem, smp, time.perf_counter() - t_wall)

    def sample(t, y):
        drive.sample(t, np.ascontiguousarray(y, dtype=np.float64), *refs, split, parallel,
                     extended, shaped)
        if smp.count[0] >= rows:
            flush()

    stops, is_sample = model.stop_time, model.stop_is_sample
    # restart at every force-law breakpoint, a sample time or not
    is_break = model.stop_is_break
    rtol = s.integrator.rtol
    max_step = s.integrator.max_step
    accepted = rejected = nfev = 0
    t, y = 0.0, model.y0.copy()
    k = 0
    message = ""
    t_wall = time.perf_counter()
    with marked_failed_if_interrupted(writer):
        while k < len(stops) and not message:
            # a segment ends at the next force-law breakpoint (or the last stop)
            end = k
            while end < len(stops) - 1 and not is_break[end]:
                end += 1
            while k <= end and stops[k] <= t:
                if is_sample[k]:
                    sample(stops[k], y)
                k += 1
            if k > end:
                continue
            solver = RK45(fun, t, y, stops[end], max_step=max_step, rtol=rtol, atol=model.atol)
            while solver.status == "running":
                before = solver.nfev
                step_message = solver.step()
                rejected += max(0, (solver.nfev - before) // solver.n_stages - 1)
                if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                    message = (f"scipy RK45 failed at t = {solver.t:.9g} s: "
                               f"{step_message or 'state became NaN/inf'}")
                    break
                accepted += 1
                threads.hold_thread_force_peak(solver.y, system, work,
                                              smp.node_thread_force_peak[smp.count[0]])
                dense = None
                while k <= end and stops[k] <= solver.t:
                    if is_sample[k]:
                        if stops[k] == solver.t:
                            yk = solver.y
                        else:
                            dense = dense or solver.dense_output()
                            yk = dense(stops[k])
                        sample(stops[k], yk)
                        if progress is not None:
                            progress(float(stops[k]))
                    k += 1
            nfev += solver.nfev
            t, y = float(solver.t), solver.y.copy()
        flush()
        wall = time.perf_counter() - t_wall
        st.clock[layout.CLOCK_TIME] = t
        st.counters[layout.ACCEPTED] = accepted
        st.counters[layout.REJECTED] = rejected
        st.counters[layout.RHS_EVALUATIONS] = nfev
        writer.set_attrs(**final_attrs(model, writer, st, mem, wall, bool(message),
                                              message))
    return close_run(writer, bool(message), message, raise_on_failure)

"""The driver of the compiled steppers: :func:`start` and :func:`advance`.

:func:`advance` steps inside compiled code through a list of stop times (output samples and
force-law breakpoints) and returns to Python only when its sample buffer is full, the
contact-event log needs flushing, the accepted steps reach ``Stepper.pause_at`` (so that the
driver in Python can write, report progress and heed signals), the run ends, or the
integration fails.

The method is an explicit code (:data:`METHODS`); the kernels receive it as compile-time
switches (:func:`switches`: ``fixed``, ``split``, ``parallel``, each None or True, see
``kernels/__init__.py``), so a run compiles its own method's code only:

===============  =======  =======  ==================================================
method           fixed    split    stepping
===============  =======  =======  ==================================================
dopri5           None     None     dopri5.integrate_to
dopri5-rkc       None     True     dopri5.integrate_to, rkc.py's damping around steps
semi-implicit    True     True     verlet.integrate_fixed, rkc.py's damping after steps
imex             None     True     imex.integrate_imex, rkc.py's damping around steps
===============  =======  =======  ==================================================

``imex`` has ``dopri5-rkc``'s switches; its stepper is chosen by one more, ``implicit``
(:func:`implicit_switch`), which only :func:`advance` takes.

Two more switches say which of the model a run uses. ``extended`` is True only in runs of the
capture system's model beyond the paper's net (``Scenario.is_extended``): a free or prescribed
body, a line (the drawstring, a tether's winch line), a thrust on a body, or a sphere, a box
or a mesh among the debris. Only they compile the lines (lines.py), the moving bodies' poses,
rates and thrust, and the sample's and the steppers' code for them. ``shaped`` (which implies
``extended``) is True only in runs with a sphere, a box or a mesh (``Scenario.has_shapes``):
only they compile those shapes' contact (``geometry.shape_contact``, the mesh's tree walk).
The paper's scenarios compile none of it.

These are the kernels' entries, the only ones that Python calls and that take the model's state
tuples (every other such kernel has no Python wrapper, ``kernels.kernel``): :func:`advance`
for the compiled steppers, :func:`evaluate` and :func:`sample` for the scipy reference, the
tests and the benchmarks. They take the tuples by reference (``refs.reference(system)``, and
so on: one pointer each, ``kernels/refs.py``), and pass the references on.
"""

from .. import kernel
from ..layout import (BUFFER_FULL, CLOCK_STEP, CLOCK_TIME, DONE, FAIL_OTHER, FAIL_TIME,
                      FAIL_WHERE, PAIR_OVERFLOW, RHS_EVALUATIONS)
from ..memory import find_candidates, update_memory
from ..rhs import rhs
from ..threads import count_snaps
from .common import record_sample, sample_rates
from .dopri5 import initial_step, integrate_to
from .imex import integrate_imex
from .verlet import integrate_fixed

DOPRI5 = 0
DOPRI5_RKC = 1
SEMI_IMPLICIT = 2
IMEX = 3
METHODS = {"dopri5": DOPRI5, "dopri5-rkc": DOPRI5_RKC, "semi-implicit": SEMI_IMPLICIT,
           "imex": IMEX}


def switches(method: int, parallel: bool, extended: bool = False, shaped: bool = False) -> tuple:
    """The compile-time switches ``(fixed, split, parallel, extended, shaped)`` of the method
    code ``method`` (:data:`METHODS`; module docstring), on all cores or not, with the capture
    system's model or the paper's net only, with the other debris shapes or not (``shaped``
    implies ``extended``): each True, or None where the run does not use it."""
    if method not in METHODS.values():
        raise ValueError(f"unknown method code {method}: one of {sorted(METHODS.values())}")
    if shaped and not extended:
        raise ValueError("the shapes' switch needs the capture system's (shaped implies "
                         "extended)")

    def on(flag: bool):
        return True if flag else None

    return (on(method == SEMI_IMPLICIT), on(method in (DOPRI5_RKC, SEMI_IMPLICIT, IMEX)),
            on(parallel), on(extended), on(shaped))


def implicit_switch(method: int):
    """The stepper switch ``implicit`` of the method code ``method``: True for ``imex`` (its
    additive Runge-Kutta stepper), else None."""
    if method not in METHODS.values():
        raise ValueError(f"unknown method code {method}: one of {sorted(METHODS.values())}")
    return True if method == IMEX else None


@kernel
def start(y, system, mem, work, st, fixed, split, parallel, extended, shaped):
    """Evaluate the rates at ``(t0, y0)`` (``rhs.rhs`` with the method's switches), register
    the contacts present at ``t0`` and pick the first step."""
    t = st.clock[CLOCK_TIME]
    if system.self_contact and not find_candidates(y, system, mem, work):
        st.fail[FAIL_TIME] = t
        st.fail[FAIL_WHERE] = mem.candidate_i.shape[0]
        st.fail[FAIL_OTHER] = mem.candidate_i.shape[0]
        return PAIR_OVERFLOW
    rhs(t, y, st.k[0], system, mem, work, fixed, split, parallel, extended, shaped)
    st.counters[RHS_EVALUATIONS] += 1
    count_snaps(work.tension, st.taut)  # sets the threads' state at t0; no snap yet
    status, refresh = update_memory(t, t, y, system, mem, work, st.fail, st.atol, extended)
    if refresh:
        rhs(t, y, st.k[0], system, mem, work, fixed, split, parallel, extended, shaped)
        st.counters[RHS_EVALUATIONS] += 1
    if st.clock[CLOCK_STEP] <= 0.0:
        st.clock[CLOCK_STEP] = initial_step(t, y, st.k[0], system, mem, work, st,
                                            int(st.settings.norm), split, parallel, extended,
                                            shaped)
    return status


@kernel(entry=True)
def advance(begin, stop_time, stop_is_sample, stop_index, y, system, mem, work, st, smp, fixed,
            split, parallel, extended, shaped, implicit):
    """Integrate through ``stop_time[stop_index[0]:]``, recording samples at the stops flagged
    in ``stop_is_sample``; return a status code (``DONE``, ``BUFFER_FULL``, ``LOG_FULL``,
    ``PAUSED`` or a negative failure). ``begin``: first :func:`start` the integration at
    ``y`` (the first call of a run). ``system`` to ``smp``: references to the state tuples
    (``refs.reference``). ``fixed``, ``split``, ``parallel``, ``extended``, ``shaped`` and
    ``implicit``: the method's compile-time switches (module docstring). Between two calls
    the state and the memory are the stepper's: ``imex`` keeps the next step's start made from
    them (``Stepper.base``, ``k[0]``, ``clock[CLOCK_PLANNED]``), and between stops its ``y``
    still owes the damping's tail (``clock[CLOCK_TAIL]``); code that changes them in between
    sets ``clock[CLOCK_PLANNED] = 0`` so that the next step makes its start anew.

    The one entry of the compiled steppers (numba compiles a kernel again into every kernel
    that calls it, docs/notes.md, "Compile time")."""
    if begin:
        status = start(y, system, mem, work, st, fixed, split, parallel, extended, shaped)
        if status != DONE:
            return status
    capacity = smp.time.shape[0]
    while stop_index[0] < stop_time.shape[0]:
        if stop_is_sample[stop_index[0]] and smp.count[0] >= capacity:
            return BUFFER_FULL
        if implicit is not None:
            status = integrate_imex(stop_time[stop_index[0]], y, system, mem, work, st, smp,
                                    split, parallel, extended, shaped)
        elif fixed is None:
            status = integrate_to(stop_time[stop_index[0]], y, system, mem, work, st, smp,
                                  split, parallel, extended, shaped)
        else:
            status = integrate_fixed(stop_time[stop_index[0]], y, system, mem, work, st, smp,
                                     split, parallel, extended, shaped)
        if status != DONE:
            return status
        if stop_is_sample[stop_index[0]]:
            sample_rates(st.clock[CLOCK_TIME], y, system, mem, work, st, split, parallel,
                         extended, shaped)
            record_sample(st.clock[CLOCK_TIME], y, system, work, smp, extended)
        stop_index[0] += 1
    return DONE


@kernel(entry=True)
def evaluate(t, y, dydt, system, mem, work, split, parallel, extended, shaped):
    """``dydt = f(t, y)`` (``rhs.rhs``), the self-contact candidates at ``y`` found first;
    returns False where there are more than ``mem`` holds (nothing evaluated). ``system``,
    ``mem``, ``work``: references (``refs.reference``)."""
    if system.self_contact and not find_candidates(y, system, mem, work):
        return False
    rhs(t, y, dydt, system, mem, work, None, split, parallel, extended, shaped)
    return True


@kernel(entry=True)
def sample(t, y, system, mem, work, st, smp, split, parallel, extended, shaped):
    """Record the sample at ``(t, y)`` into the next row of ``smp`` (``common.record_sample``);
    ``system`` to ``smp``: references (``refs.reference``)."""
    sample_rates(t, y, system, mem, work, st, split, parallel, extended, shaped)
    record_sample(t, y, system, work, smp, extended)

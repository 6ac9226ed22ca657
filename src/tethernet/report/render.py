"""Markdown of the validation report, section by section, from measurements and verdicts.

:func:`render` takes the measurements (:func:`tethernet.report.measure.all_measurements`, by
measure function), the claims' outcomes (:func:`tethernet.report.claims.outcome`) and the
study's particulars (:class:`Meta`), and writes the document. It judges nothing: whether a
claim is reproduced comes from its outcome; this module only words it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .claims import (BY_ID, CLAIMS, NOT_MEASURED, NOT_REPRODUCED, REPRODUCED, is_measured,
                     paper_value)

MODEL_NAMES = {"zhang_sharf": "Zhang-Sharf", "herbert_mcwhannel": "Herbert-McWhannel",
               "lankarani_nikravesh": "Lankarani-Nikravesh", "lee_wang": "Lee-Wang",
               "hunt_crossley": "Hunt-Crossley", "linear": "linear (Kelvin-Voigt)"}
PAPER_CPU = "Intel Core i7-4712HQ @ 2.30 GHz (2014 laptop), Matlab ode45"
MISSING = "not measured in this study"
EVENT_NAMES = {"first_contact_s": "first contact", "closure_s": "closure",
               "reopen_s": "re-opening"}


@dataclass(frozen=True)
class Meta:
    """What the report says about how it was made: when, by which code, on which machine,
    with which study folder and figures (name -> link)."""

    generated: str
    elapsed_s: float
    version: str
    revision: str
    fingerprint: str
    machine: str
    jobs: int
    study: str
    quick: bool
    figures: dict[str, str] = field(default_factory=dict)
    figure_warnings: list[str] = field(default_factory=list)


# ---------------------------------------------------------------- formatting

def f(v, digits: int = 4, unit: str = "") -> str:
    """A number with ``digits`` significant digits, or '-' when missing."""
    if not is_measured(v):
        return "-"
    s = f"{float(v):.{digits}g}"
    return f"{s} {unit}".rstrip() if unit else s


def ft(v, unit: str = " s", digits: int = 3) -> str:
    """A time with fixed decimals, or '-'."""
    return f"{float(v):.{digits}f}{unit}" if is_measured(v) else "-"


def pct(v, digits: int = 3) -> str:
    """A fraction as a percentage, or '-'."""
    return f"{100.0 * float(v):.{digits}g} %" if is_measured(v) else "-"


def diff(ours, paper, unit: str = " s", digits: int = 3) -> str:
    """ours - paper with its sign, or '-'."""
    if not (is_measured(ours) and is_measured(paper)):
        return "-"
    return f"{float(ours) - float(paper):+.{digits}f}{unit}"


def rel(ours, paper) -> str:
    """ours / paper - 1 in whole percent with its sign, or '-'."""
    if not (is_measured(ours) and is_measured(paper)) or paper == 0:
        return "-"
    return f"{100.0 * (float(ours) / float(paper) - 1.0):+.0f} %"


def ms(seconds, digits: int = 3) -> str:
    """A duration given in s, in ms with ``digits`` significant digits, or '-'."""
    return f(seconds * 1e3 if is_measured(seconds) else None, digits)


def table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def image(figs: dict[str, str], name: str, caption: str) -> str:
    """A figure with its caption, or a note that the study did not draw it."""
    if name not in figs:
        return f"*({caption}: figure not drawn in this study.)*\n"
    return f"![{caption}]({figs[name]})\n\n*{caption}*\n"


def paper_minutes() -> dict[str, tuple[float, float]]:
    """The paper's Matlab minutes of each configuration's capture that it gives (Fig. 10(a))."""
    return {c.name: c.paper for claim in CLAIMS if claim.measure == "wall_times"
            for c in claim.checks}


# ---------------------------------------------------------------- 1. the summary table

def verdict(o: str, yes: str | Callable[[], str] = "reproduced",
            no: str | Callable[[], str] = "**not reproduced**") -> str:
    """The words for outcome ``o`` of a judged claim: ``yes`` if reproduced, ``no`` if not
    (either may be a function, called only when its words are used)."""
    if o == NOT_MEASURED:
        return MISSING
    text = yes if o == REPRODUCED else no
    return text() if callable(text) else text


ROWS: dict[str, Callable[[dict, str], tuple[str, str, str]]] = {}


def _row(claim_id: str):
    """Register the function that writes claim ``claim_id``'s cells: (ours, difference,
    verdict) from the measurements and the claim's outcome."""
    def register(fn):
        ROWS[claim_id] = fn
        return fn
    return register


@_row("deployment.first_peak")
def _first_peak(m, o):
    d = m["deployment"]
    return (f"{ft(d['first_peak_37'])} and {ft(d['first_peak_1'])}",
            diff(d["first_peak_37"], paper_value("deployment.first_peak", "first_peak_37")),
            verdict(o, "reproduced (the corner threads become taut at 0.3604 s, docs/model.md "
                       "§12)"))


@_row("deployment.second_peak")
def _second_peak(m, o):
    return ft(m["deployment"]["second_peak_1"]), "-", verdict(o, "reproduced (qualitative)", "")


@_row("deployment.inward")
def _inward(m, o):
    d = m["deployment"]
    return (f"8 at {ft(d['first_peak_8'])}, 15 at {ft(d['first_peak_15'])}; order {d['order']}",
            "-", verdict(o))


@_row("deployment.symmetry")
def _symmetry(m, o):
    d = m["deployment"]
    return (f"largest mirror error {f(d['mirror_error'], 2, 'm')} (at "
            f"{ft(d['mirror_error_time'])}; the net spans {d['span']:.1f} m at the start)", "-",
            verdict(o))


@_row("deployment.matlab_time")
def _deployment_time(m, o):
    w = m["deployment"]["wall_time_s"]
    matlab = paper_value("deployment.matlab_time", "wall_time_s")
    return (f(w, 3, "s"), f"{matlab / w:.0f}x less" if is_measured(w) else "-",
            BY_ID["deployment.matlab_time"].no_verdict)


@_row("capture.first_contact")
def _first_contact(m, o):
    fc = m["first_contact"]
    if not fc:
        return "-", "-", MISSING
    return (f"{ft(fc['earliest'], ' s', 4)} in all {fc['models']} models (spread "
            f"{fc['spread']:.1g} s)", diff(fc["mean"], paper_value("capture.first_contact",
                                                                     "mean")), verdict(o))


@_row("capture.closure")
def _closure(m, o):
    c = m["closure"]
    if not c:
        return "-", "-", MISSING
    late = c["mean"] - paper_value("capture.closure", "mean")
    return (f"{ft(c['earliest'])} ({c['earliest_model']}) to {ft(c['latest'])} "
            f"({c['latest_model']})",
            f"{diff(c['earliest'], paper_value('capture.closure', 'earliest'))} / "
            f"{diff(c['latest'], paper_value('capture.closure', 'latest'))}",
            verdict(o, "reproduced", lambda: (
                f"**not reproduced**: {late:+.2f} s on average against the middle of the paper's "
                "span, in every model, far beyond the integration spread "
                f"({f(c['spread'], 2, 's')}). Open question: nothing in docs/model.md §9-12 "
                "explains it; "
                "the timing of the deployment (the beta of docs/model.md §12, the initial "
                "corner-mass "
                "positions) is the first suspect. Between models closure differs by "
                f"milliseconds (earliest {c['earliest_model']}, latest {c['latest_model']}; "
                "paper: LW, linear; section 4)")))


@_row("capture.reopen_without_friction")
def _reopen_without(m, o):
    r = m["reopening"]
    return (ft(r["without_friction"]), diff(r["without_friction"], paper_value(
        "capture.reopen_without_friction", "without_friction")),
            MISSING if o == NOT_MEASURED else BY_ID["capture.reopen_without_friction"].no_verdict)


@_row("capture.reopen_with_friction")
def _reopen_with(m, o):
    r = m["reopening"]
    ours = (ft(r["with_friction"]),
            diff(r["with_friction"], paper_value("capture.reopen_with_friction",
                                                 "with_friction")))
    if o == NOT_MEASURED:
        return (*ours, MISSING if not is_measured(r["with_friction"]) else
                "the sensitivity runs are not in this study")
    why = (f"the tolerance / norm reruns of HC with friction alone move it by "
           f"{r['spread']:.2f} s, more than our {abs(r['friction_delay']):.2f} s difference "
           "with and without friction: re-opening times cannot separate the models (docs/model.md "
           "§12; "
           "section 4)")
    return (*ours, verdict(o, "reproduced within the sensitivity; " + why,
                           "**not reproduced** (our order is reversed), but " + why))


@_row("capture.corner_collision")
def _corner_collision(m, o):
    t = m["corner_collision"]["time"]
    return ft(t), diff(t, paper_value("capture.corner_collision", "time")), verdict(o)


@_row("capture.node15_peak")
def _node15_peak(m, o):
    n = m["node15"]
    paper = paper_value("capture.node15_peak", "peak")
    return (f(n["peak"], 4, "N") + (f" (v0 = {n['v0']:.3f} m/s)" if is_measured(n["v0"])
                                    else ""),
            rel(n["peak"], paper),
            verdict(o, "reproduced",
                    f"**not reproduced** ({rel(n['peak'], paper)}). A Hertz peak grows as "
                    "kbar^0.4 v0^1.2, and the paper gives neither node 15's impact speed nor its "
                    "penetration, so the cause cannot be located: open question (the parameter "
                    "study, section 7, shows what would give 1200 N)"))


@_row("capture.node15_duration")
def _node15_duration(m, o):
    d = m["node15"]["duration"]
    return (f(d * 1e3 if is_measured(d) else None, 3, "ms"),
            rel(d, paper_value("capture.node15_duration", "duration")),
            verdict(o, "reproduced (\"about\": a Hertz impact at this speed and stiffness lasts "
                       "0.12-0.14 ms, cf. the impact bench)"))


@_row("capture.node15_rest")
def _node15_rest(m, o):
    rest = m["node15"]["rest"]
    if not rest:
        return "-", "-", verdict(o)
    return (f"median {rest[0]:.2f} N (5-95 %: {rest[1]:.2f}-{rest[2]:.2f} N, over "
            f"{rest[3][0]:.3f}-{rest[3][1]:.3f} s)",
            diff(rest[0], paper_value("capture.node15_rest", "resting_force"), " N", 2),
            verdict(o))


@_row("capture.contacts_first_impact")
def _contacts_first_impact(m, o):
    c = m["contacts"]
    n = c["at_first_impact"]
    return (f(n), diff(n, paper_value("capture.contacts_first_impact", "at_first_impact"), "",
                       0),
            verdict(o, lambda: "reproduced (nodes " + ", ".join(map(str, c["top_nodes"]))
                    + " on the top face)"))


@_row("capture.contacts_195")
def _contacts_195(m, o):
    c = m["contacts"]
    most = c["most_near_195"]
    gap = c["wave_gap"]
    faces = "; the paper's `faces` geometry gives the same (section 7)" \
        if m["parameters"] else ""
    return (f"{f(c['at_195'])} at 1.950 s; at most {f(most)} "
            f"(at {ft(c['most_near_195_time'], ' s', 4)})" if c["at_195"] is not None else "-",
            diff(most, paper_value("capture.contacts_195", "most_near_195"), "", 0),
            verdict(o, "reproduced", lambda: (
                f"**not reproduced**: our first lateral wave is {c['first_wave_size']} nodes "
                "(those next to the top-face four"
                + (f"; the next wave follows {gap:.2f} s later" if gap else "")
                + f"). Open question{faces}")))


@_row("capture.contacts_later")
def _contacts_later(m, o):
    c = m["contacts"]
    most = c["later_most"]
    return (f"more than 8 in {pct(c['later_share_over_8'])} of the samples after 2.5 s; at most "
            f"{f(most)}" if most is not None else "-",
            diff(most, paper_value("capture.contacts_later", "later_most"), "", 0),
            verdict(o, "reproduced", "**not reproduced**: fewer simultaneous contacts (cf. the "
                                     "smaller lateral wave)"))


@_row("capture.linear_deficit")
def _linear_deficit(m, o):
    d = m["linear_deficit"]["deficit"]
    paper = paper_value("capture.linear_deficit", "deficit")
    return (pct(d), f"{100 * (d - paper):+.1f} points" if is_measured(d) else "-",
            verdict(o, "reproduced (with the linear stiffness of docs/model.md §12: delta_max = "
                       "the largest penetration of Hunt-Crossley's first impact)"))


@_row("capture.low_restitution")
def _low_restitution(m, o):
    rs = m["restitution"]
    if not rs:
        return "-", "-", MISSING
    paper = paper_value("capture.low_restitution", "all")
    return (f"{pct(rs['all'])} of {rs['n']} (1 - alpha_c v0)",
            f"{100 * (rs['all'] - paper):+.1f} points",
            verdict(o, "reproduced",
                    "**not reproduced**: with alpha_c = 0.05 a node must hit at more than 6 m/s "
                    f"(the fastest here: {f(rs['max_v0'], 3, 'm/s')}); only corner-mass pairs "
                    "(alpha_c = 0.25) go below 0.7. Open question (section 3)"))


@_row("capture.friction_motion")
def _friction_motion(m, o):
    fm = m["friction_motion"]
    before, last, dcl = fm["before"], fm["last"], fm["closure_change"]
    return ((f"RMS node distance with / without friction {before[1]:.2f} m at {before[0]:g} s, "
             f"{last[1]:.2f} m at {last[0]:g} s; closure "
             f"{'-' if dcl is None else f'{dcl:+.3f} s'}") if before else "-", "-",
            verdict(o, "reproduced", ""))


def _capture_time(claim_id: str):
    @_row(claim_id)
    def cells(m, o):
        name = BY_ID[claim_id].checks[0].name
        lo, hi = paper_minutes()[name]
        w = m["wall_times"].get(name)
        return (f(w, 3, "s"), f"{60 * 0.5 * (lo + hi) / w:.0f}x less" if is_measured(w) else "-",
                MISSING if o == NOT_MEASURED else BY_ID[claim_id].no_verdict)
    return cells


for _claim in CLAIMS:
    if _claim.measure == "wall_times":
        _capture_time(_claim.id)


def _chaos(m) -> str:
    scatter = m["cost"]["atol_scatter"]
    return (f"; a 1 % change of atol alone moves HC's evaluations by {100 * scatter:.0f} % "
            "(section 4), so one run's cost ratio is that uncertain" if scatter is not None
            else "")


@_row("cost.friction_factor")
def _friction_factor(m, o):
    c = m["cost"]
    wr, er = c["wall_ratio"], c["evaluation_ratio"]
    return (f"wall {f(wr, 3)}, right-hand-side evaluations {f(er, 3)}" if er else "-", "-",
            verdict(o, lambda: f"roughly reproduced ({er:.2f}x in evaluations; wall times are "
                               f"too noisy on a shared machine to say more{_chaos(m)})",
                    lambda: f"partly: friction costs {er:.2f}x here, not 2.2x{_chaos(m)}"))


@_row("cost.ln_slowest")
def _ln_slowest(m, o):
    c = m["cost"]
    lw, le = c["ln_wall_ratio"], c["ln_evaluation_ratio"]
    return ((f"LN / HC: wall {lw:.2f}, right-hand-side evaluations {le:.2f}; most evaluations: "
             f"{c['most_evaluations']}") if le is not None else "-", "-",
            verdict(o, lambda: f"reproduced{_chaos(m)}",
                    lambda: f"**not reproduced**: LN costs {le:.2f}x HC here. The paper reports "
                            "\"numerical difficulties\" with the models whose damping depends on "
                            "the restitution, without describing them; none occurred here "
                            f"(every run completed). Open question{_chaos(m)}"))


assert set(ROWS) == set(BY_ID), set(BY_ID) ^ set(ROWS)


def summary(m, outcomes) -> list[str]:
    """Section 1: one line per claim, paper against ours, and the claims not reproduced."""
    rows = [[c.quantity, c.paper, *ROWS[c.id](m, outcomes[c.id])] for c in CLAIMS]
    missed = [c.quantity.split(": ", 1)[-1] for c in CLAIMS
              if outcomes[c.id] == NOT_REPRODUCED]
    return ["## 1. Every number of docs/model.md §13, paper against ours\n",
            table(["quantity", "paper", "ours", "difference", "reproduced? / reason"], rows),
            "",
            f"{len(missed)} of the {len(rows)} lines are not reproduced"
            + (": " + "; ".join(missed) + "." if missed else ".")
            + " No parameter was changed to close any gap; the parameter study of section 7 "
            "shows, apart, what it would take for the first-impact force.\n"]


# ---------------------------------------------------------------- the other sections

def header(meta: Meta) -> list[str]:
    """Title, what the report is, and how, when and where it was made."""
    out = ["# Validation against Botta, Sharf and Misra (2017)\n",
           "Every number the paper reports for its deployment and capture simulations "
           "(docs/model.md §13) beside what this simulator gives, from runs made for this "
           "report. Nothing was tuned: the runs use the built-in scenarios (docs/model.md §11) "
           "with the "
           "parameters of docs/model.md §9 and the choices of docs/model.md §12. Where the paper's "
           "number is not "
           "reproduced the table says so and gives the reason where one is known.\n"]
    if meta.quick:
        out.append("> **Shortened study (quick mode).** The captures stop shortly after the "
                   "first contact and only some configurations were run; most capture numbers "
                   "below are therefore missing ('-'). Regenerate with "
                   "`python scripts/make_validation.py` for the full report.\n")
    out += [f"* Generated {meta.generated} by `tethernet.report.generate` (`python "
            f"scripts/make_validation.py`) in {meta.elapsed_s:.0f} s; tethernet {meta.version}, "
            f"git revision {meta.revision}, source fingerprint {meta.fingerprint} (SHA-256 of "
            "`src/tethernet/**/*.py`).",
            f"* Machine: {meta.machine}. The captures ran {meta.jobs} at a time "
            "(`compare(jobs=...)`), each in its own process with one thread; wall times are "
            "therefore those of a loaded machine. Right-hand-side evaluations, which do not "
            "depend on the machine, are given beside them.",
            f"* Study folder: `{meta.study}` (results files of every run, `comparison.csv`, "
            "`sensitivity.csv`).\n"]
    return out


def deployment(m, figs) -> list[str]:
    """Section 2: the deployment run, its tension peaks and figures."""
    d = m["deployment"]
    return [
        "## 2. Deployment (Section IV.A)\n",
        f"`tethernet.run(\"deployment\")`: 2.5 s, {d['steps']} steps, "
        f"{d['rhs_evaluations']} right-hand-side evaluations, {f(d['wall_time_s'], 3, 's')} "
        f"wall (Matlab: {paper_value('deployment.matlab_time', 'wall_time_s'):g} s). Energy "
        f"balance error {f(d['energy_balance_error'], 2)} (relative), linear momentum drift "
        f"{f(d['momentum_drift'], 2)} (relative); the largest distance between a node and the "
        f"mirror image of its partner under the square's reflections is "
        f"{f(d['mirror_error'], 2, 'm')}.\n",
        "Peaks of the resultant thread force (peak-hold samples `node_thread_force_peak`, "
        "local maxima above 10 % of the node's largest force):\n",
        table(["node", "first peaks (t, force)"],
              [[n, ", ".join(f"{t:.3f} s ({v:.0f} N)" for t, v in d["peaks"][n]) or "-"]
               for n in (37, 1, 8, 15)]),
        f"\nOrder of the first peaks: {d['order']} (paper: 37 and 1 at 0.36 s, then 8, then "
        "15). Wall times exclude numba's compilation or cache load (once per process).\n",
        image(figs, "fig07.png", "Thread force on nodes 37, 1, 8, 15 (paper Fig. 7)"),
        image(figs, "fig06.png", "Coordinates of symmetric node groups (paper Fig. 6)"),
        image(figs, "fig05.png", "Deployment snapshots (paper Fig. 5)")]


def _node15_text(m) -> list[str]:
    n = m["node15"]
    if not n["contacts"]:
        return ["Node 15 has no debris contact in this study.\n"]
    n1, rest = n["contacts"][0], n["rest"]
    nxt = "; ".join(
        f"{x['onset_s']:.4f} s ({x['peak_normal_force']:.3g} N, "
        f"{1e3 * ((x['end_s'] if np.isfinite(x['end_s']) else n['t_end']) - x['onset_s']):.3g}"
        " ms)" for x in n["contacts"][1:4])
    text = (f"In the run \"{n['label']}\", node 15 touches the top face at "
            f"{n1['onset_s']:.6f} s with v0 = {n1['v0']:.3f} m/s, peaks at "
            f"{n1['peak_normal_force']:.0f} N {1e3 * (n1['peak_time_s'] - n1['onset_s']):.3f}"
            f" ms later and leaves after {1e3 * (n1['end_s'] - n1['onset_s']):.3f} ms. "
            + (f"Its next contacts begin at {nxt}." if nxt else ""))
    if rest:
        text += (f" Between {rest[3][0]:.3f} and {rest[3][1]:.3f} s it rests on the face "
                 f"with a median normal force of {rest[0]:.2f} N. This is the paper's "
                 "description of Fig. 12(b): a second peak, an oscillation that settles "
                 "at about 2 N, then a third peak.")
    by_model = m["node15_by_model"]
    deficit = m["linear_deficit"]["deficit"]
    out = [text + "\n",
           table(["model (with friction unless said)", "node 15 peak (N)", "vs HC",
                  "duration (ms)"],
                 [[label, f(peak), rel(peak, by_model["hc"]), ms(duration)]
                  for label, peak, duration in by_model["rows"]])]
    spread = by_model["nonlinear_spread"]
    if spread is not None and is_measured(deficit):
        out.append(f"\nThe non-linear models lie within {100 * spread:.0f}"
                   f" % of each other; the linear model is {pct(deficit)} below Hunt-Crossley "
                   "(paper: about 25 %). The paper's Fig. 12(a) shows the same grouping, and the "
                   "linear model's force that jumps at onset and pulls at separation.\n")
    else:
        out.append("")
    return out


def capture(m, figs) -> list[str]:
    """Section 3: the seven configurations, node 15's first impact, the number of contacts,
    restitution, friction's effect on the motion, friction on node 15."""
    out = ["## 3. Capture (Section IV.B)\n",
           "`tethernet.compare.compare` ran the seven configurations of the paper's Fig. 10 on "
           "the capture scenario (8 s). The table is `comparison.md` of the study:\n",
           table(["configuration", "first contact (s)", "closure (s)", "re-opening (s)",
                  "node 15 peak (N)", "node 15 impact (ms)", "most contacts", "contacts",
                  "e < 0.7", "energy error", "status"],
                 [[r["label"], ft(r["first_contact_s"], ""), ft(r["closure_s"], ""),
                   ft(r["reopen_s"], ""), f(r["node15_peak_force_N"]),
                   ms(r["node15_impact_duration_s"]), r["max_simultaneous_contacts"],
                   r["contact_count"], pct(r["low_restitution_share"], 2),
                   f(r["energy_balance_error"], 2), r["status"]]
                  for r in m["comparison"]["rows"]]),
           "\nClosure: all four corner masses within Rcyl/2 of the axis; re-opening: all four "
           "farther than Rcyl after closure; first contact: any node touches the cylinder "
           "(docs/model.md §12). The node 15 peak and duration come from the contact-event log, "
           "which "
           "records every accepted step.\n",
           image(figs, "fig10b.png", "Capture events per model, ours (filled) and the paper's "
                 "(open) (paper Fig. 10(b))"),
           "### Node 15's first impact\n",
           *_node15_text(m),
           image(figs, "fig12.png", "Normal force of node 15 during its first impact, every "
                 "normal model with friction (paper Fig. 12(a))"),
           image(figs, "fig12b.png", "Normal force of node 15 over its next contacts, every "
                 "normal model with friction (paper Fig. 12(b))"),
           image(figs, "fig11.png", "Contact force on node 15 (top face) and node 9 (lateral "
                 "face): HC, linear and ZS (paper Fig. 11)"),
           "### Number of contacts\n"]
    c = m["contacts"]
    if m["node15"]["contacts"]:
        faces = c["by_face"]
        waves = "; ".join(f"{t:.3f} s: nodes {', '.join(map(str, w))}"
                          for t, w in c["waves"][:3])
        out.append(
            f"From the event log (every accepted step; the sampled count of Fig. 13, every "
            f"5 ms, misses impacts of 0.1 ms): {c['at_first_impact']} node-debris contacts at "
            f"node 15's first peak, {f(c['at_195'])} at 1.950 s, at most "
            f"{f(c['most_near_195'])} at {ft(c['most_near_195_time'], ' s', 4)}. First contacts "
            f"with the lateral face, in waves: {waves or '-'}. Over the run: {c['total']} "
            f"contacts, at most {c['most_at_once']} at once; node-debris contacts by face (top, "
            f"lateral, bottom, rims): {faces[1]}, {faces[2]}, {faces[3]}, "
            f"{faces[4] + faces[5]}; node-node contacts: {c['node_node']}.\n")
    out += [image(figs, "fig13.png", "Number of simultaneous contacts (sampled), HC with "
                  "friction (paper Fig. 13)"),
            "### Restitution\n"]
    rs = m["restitution"]
    if rs:
        out.append(
            f"Of the {rs['n']} contacts of Hunt-Crossley with friction ({rs['n_debris']} "
            f"node-debris, {rs['n_self']} node-node), {rs['n_low']} have a nominal "
            f"restitution 1 - alpha_c v0 below 0.7: {pct(rs['all'])} of all, "
            f"{pct(rs['debris'])} of the node-debris ones, {pct(rs['self'])} of the node-node "
            "ones. With alpha_c = 0.05 (Al-Kevlar, Kevlar-Kevlar, Table 6) e < 0.7 needs "
            f"v0 > 6 m/s; the fastest onset here is {rs['max_v0']:.2f} m/s. Only corner "
            "mass-corner mass contacts (Al-Al, alpha_c = 0.25: e < 0.7 above 1.2 m/s) reach "
            "it. We cannot see how the paper's 4 % follows from its Table 6. If it counted the "
            f"measured exit-speed ratio instead, ours is {pct(rs['exit_ratio'])}, but in a "
            "net that ratio is no restitution (the threads pull the node during the contact). "
            "Open question.\n")
    else:
        out.append("Not measured in this study (needs Hunt-Crossley with friction).\n")
    out.append("### Effect of friction and of the normal model on the motion\n")
    fm = m["friction_motion"]
    if fm["with_without"]:
        out += [table(["t (s)", "HC with vs without friction: RMS / max (m)",
                       "HC vs linear, both with friction: RMS / max (m)"],
                      [[f"{t:g}", f"{a:.3f} / {b:.3f}",
                        next((f"{x[1]:.3f} / {x[2]:.3f}" for x in fm["hc_linear"] if x[0] == t),
                             "-")]
                       for t, a, b in fm["with_without"]]),
                "\nDistance between the same node in two runs. As in the paper (Fig. 8 and 9), "
                "the runs agree closely until the net wraps the cylinder and part further after "
                "the corner masses collide (about 5 s). With and without friction, closure "
                f"differs by {_signed(fm['closure_change'])} and re-opening by "
                f"{_signed(fm['reopen_change'])}, the latter within the integration sensitivity "
                "(section 4).\n"]
    else:
        out.append("Needs Hunt-Crossley with and without friction; not in this study.\n")
    out += [image(figs, "fig08.png", "Capture snapshots, HC (blue) and linear (red), both with "
                  "friction (paper Fig. 8)"),
            image(figs, "fig09.png", "Capture snapshots, HC with (blue) and without (red) "
                  "friction (paper Fig. 9)"),
            "### Friction on node 15\n",
            "Fig. 14 of the paper checks the friction model on node 15: transitions between "
            "stick and slip, |F_t| <= mu F_n with equality while slipping, and friction "
            "opposite to the sliding velocity. Ours, over node 15's resting contact (samples "
            "every 5 ms; the bench of section 6 checks the same at every step):\n",
            image(figs, "fig14.png", "Friction on node 15, HC with friction (paper Fig. 14)"),
            image(figs, "energy_capture.png", "Energy terms and work-energy balance of the "
                  "capture, HC with friction")]
    return out


def _signed(seconds) -> str:
    """A difference of two times, signed, in s with 3 decimals, or '-'."""
    return f"{float(seconds):+.3f} s" if is_measured(seconds) else "-"


def sensitivity(m) -> list[str]:
    """Section 4: the reruns of HC with friction that change only the integration, their
    spread of each event, and each model's event differences against that spread."""
    s = m["sensitivity"]
    sens, spread = s["rows"], s["spread"]
    out = ["## 4. Sensitivity of the events to the integration\n"]
    if not sens:
        return out + ["The sensitivity reruns were not part of this (shortened) study.\n"]
    out += ["Hunt-Crossley with friction again, changing only how it is integrated "
            "(`sensitivity.md` of the study):\n",
            table(["run", "first contact (s)", "closure (s)", "re-opening (s)", "steps",
                   "RHS evaluations", "contacts", "wall (s)"],
                  [[r["label"], ft(r["first_contact_s"], "", 4), ft(r["closure_s"], "", 4),
                    ft(r["reopen_s"], "", 3), r["steps_accepted"], r["rhs_evaluations"],
                    r["contact_count"], f(r["wall_time_s"], 3)] for r in sens]),
            "\nSpread (largest minus smallest) of each event over these runs: "
            + ", ".join(f"{EVENT_NAMES[k]} {f(v, 2, 's')}" for k, v in spread.items()) + ".\n"]
    differences = s["differences"]
    if s["first_contact_max"] is not None:
        out.append(f"First contact is the same in every model to {s['first_contact_max']:.1g} s "
                   "(before it the models do not differ: nothing touches).\n")
    lines = [[EVENT_NAMES[key], label, f"{d:+.4f} s", f(spread.get(key), 2, "s"),
              "**exceeds**" if big else "within"]
             for key in ("closure_s", "reopen_s") for label, big, d in differences.get(key, [])]
    out += ["Each model's closure and re-opening minus those of Hunt-Crossley with friction, "
            "against that spread:\n",
            table(["event", "model", "difference to HC, friction", "sensitivity spread",
                   "difference exceeds the spread?"], lines),
            ""]
    for key in ("closure_s", "reopen_s"):
        v = differences.get(key, [])
        over = [label for label, big, _ in v if big]
        out.append(f"* {EVENT_NAMES[key].capitalize()}: {len(over)} of {len(v)} model "
                   "differences exceed the spread" + (f" ({'; '.join(over)})" if over else "")
                   + ".")
    span = s["model_span"]
    out.append(f"* Over the seven models the events span {f(span['closure_s'], 2, 's')} "
               f"(closure) and {f(span['reopen_s'], 2, 's')} (re-opening), against "
               f"{f(spread.get('closure_s'), 2, 's')} and {f(spread.get('reopen_s'), 2, 's')} "
               "from the integration alone.\n")
    scl, sro = spread.get("closure_s"), spread.get("reopen_s")
    over_cl = [label for label, big, _ in differences.get("closure_s", []) if big]
    cl_d = [abs(d) for _, _, d in differences.get("closure_s", [])]
    text = (f"So: closure is robust (a spread of {f(scl, 2, 's')}). "
            + ("No model's closure differs from HC's by more than that, so the models' "
               "ranking at closure is not resolved" if not over_cl else
               f"{len(over_cl)} of {len(cl_d)} models differ from HC's closure by more "
               f"than that, but by at most {1e3 * max(cl_d):.0f} ms: the models do change "
               "the closure, by milliseconds")
            + " (the paper's span, 4.72 to 4.75 s, is 0.03 s; our closure is about 0.1 s later "
              "than the paper's in every model). ")
    if is_measured(sro):
        text += (f"Re-opening moves by {sro:.2f} s when only the tolerance or the error "
                 "norm changes, so a model-to-model difference in re-opening means "
                 "little unless it clearly exceeds that (docs/model.md §12)")
        if s["reopen_excess"] is not None:
            n_over = sum(1 for _, big, _ in differences.get("reopen_s", []) if big)
            text += (f"; the {n_over} that exceed it do so by at most "
                     f"{s['reopen_excess']:.1f}x, and the spread comes from four runs of one "
                     "model, an estimate rather than a bound")
        delay = s["delay"]
        text += (f". The paper's difference between HC with friction (6.8 s) and without "
                 f"(6.0 s), {s['paper_delay']:.1f} s, is "
                 + ("larger" if s["paper_delay_exceeds_spread"] else "smaller")
                 + " than our spread; ours is "
                 + (f"{delay:+.2f} s ({'the same' if s['delay_same_sign'] else 'the opposite'}"
                    " sign)" if delay is not None else "not measured")
                 + "; the paper did not measure its own sensitivity.")
    text += (" The number of contacts changes with the tolerance too ("
             + ", ".join(f"{r['contact_count']}" for r in sens) + " in the runs above: "
             "many late contacts are brief re-touches at micrometre penetration), while "
             "node 15's first impact is the same in all of them ("
             + ", ".join(f(r["node15_peak_force_N"], 5, "N") for r in sens) + ").\n")
    return out + [text]


def cost(m, meta: Meta) -> list[str]:
    """Section 5: each configuration's wall time and evaluations beside the paper's minutes."""
    c = m["cost"]
    minutes = paper_minutes()
    rows = []
    for r in m["comparison"]["rows"]:
        lo_hi = minutes.get(r["config"])
        paper = ("-" if lo_hi is None else f"{lo_hi[0]:g}" if lo_hi[0] == lo_hi[1]
                 else f"{lo_hi[0]:g}-{lo_hi[1]:g}")
        rows.append([r["label"], paper, f(r["wall_time_s"], 3), r["steps_accepted"],
                     r["steps_rejected"], r["rhs_evaluations"],
                     f(c["relative_evaluations"][r["config"]], 3)])
    er, scatter = c["evaluation_ratio"], c["atol_scatter"]
    return [
        "## 5. Computational cost\n",
        f"The paper: {PAPER_CPU}. Ours: {meta.machine}; the compiled (numba) Dormand-Prince "
        f"5(4) at the same tolerance, {meta.jobs} runs at a time, one thread each.\n",
        table(["configuration", "paper (min)", "ours, wall (s)", "steps", "rejected",
               "RHS evaluations", "RHS evaluations / HC without friction"], rows),
        "\nThe paper's Fig. 10(a) has a bar for every model, but its text gives minutes only "
        "for the four above; the others are left blank rather than guessed. "
        + (f"Friction costs {er:.2f}x in right-hand-side evaluations here (paper: 2.2-2.4x in "
           "time). " if er else "")
        + (f"The models with friction cost between {c['least_with_friction']:.2f}x and "
           f"{c['most_relative']:.2f}x HC without friction in evaluations; "
           "the paper found LN about twice as slow as HC and LW."
           if c["least_with_friction"] is not None else "")
        + " Wall times were measured with the runs sharing the machine (see the machine "
          "line above); the evaluation counts do not depend on it"
        + (f", but they are one draw each: after its impacts the capture is chaotic, and "
           f"changing atol by 1 % moves HC's evaluations by {100 * scatter:.0f} % (section 4; "
           "`benchmarks/run.py --perturb` measures the spread of any case)"
           if scatter is not None else "") + ".\n",
        image(meta.figures, "fig10a.png", "Integration time per model, ours (s) and the "
              "paper's (min) (paper Fig. 10(a))")]


def checks(m, quick: bool) -> list[str]:
    """Section 6: the ground impact against free fall, the impact bench against docs/model.md §7's
    restitution, the drag bench against Coulomb friction."""
    g, b = m["ground"], m["impact_bench"]
    out = ["## 6. Checks with an exact answer\n",
           "### Ground impact (analytic touchdown)\n",
           f"`tethernet.run(\"ground-impact\")` ({'0.6 s' if quick else '2 s'}): the flat net "
           "falls from 1 m under 9.81 m/s^2; a node in free fall touches at "
           f"t = sqrt(2 (1 - R_i) / g). Status {g['status']}. Touchdown in order:\n",
           table(["nodes", "count", "analytic", "first onset (event log)", "largest error"],
                 [[kind, n, f"{exact:.6f} s", f"{onset:.6f} s", f"{err:+.1e} s"]
                  for kind, n, exact, onset, err in g["rows"]]),
           f"\nThe first to land ({g['first_touch']:.4f} s, the corner masses) land to "
           "rounding. The others are no longer in free fall when they land: the corner masses' "
           "bounce reaches the net through the corner threads within milliseconds, so their "
           f"error is physics, not detection (largest for the {g['worst_kind']}, which hang on "
           "the corner threads). "
           + (f"{g['untouched']} nodes did not touch the ground." if g["untouched"] else
              "Every node touched the ground.") + "\n",
           "### Single impact bench (docs/model.md §7)\n",
           "`tethernet.calibration.impact(model, 4.0)`: an inner node (9.048e-3 kg) hits the "
           f"aluminium plane at 4 m/s, alpha_c = {b['alpha_c']:g} s/m, no friction. "
           "Expected restitution: the root of ln((1 + a)/(1 - e a)) = (1 + e) a with "
           "a = lambda v0 / kbar for the Hertz-type models; exp(-xi pi / sqrt(1 - xi^2)) with "
           f"xi = {b['linear_xi']:g} for the linear model (unclamped, docs/model.md §7).\n",
           table(["model", "restitution (bench)", "analytic", "error", "1 - alpha_c v0",
                  "peak force (N)", "duration (ms)", "max penetration (m)"],
                 [[MODEL_NAMES[r["model"]], f"{r['restitution']:.5f}",
                   f"{r['analytic_restitution']:.5f}",
                   f"{r['restitution'] - r['analytic_restitution']:+.1e}",
                   f"{r['nominal_restitution']:.4f}", f"{r['peak_force_N']:.1f}",
                   f"{1e3 * r['duration_s']:.4f}", f"{r['max_penetration_m']:.3e}"]
                  for r in b["rows"]])]
    hcb = b["hunt_crossley"]
    exact = ", ".join(MODEL_NAMES[x] for x in b["at_nominal"]) or "no model"
    out.append(f"\nEvery model matches its analytic restitution to {b['worst_error']:.1g}. Only "
               f"{exact} recovers the nominal 1 - alpha_c v0; "
               f"Hunt-Crossley gives {hcb['restitution']:.4f} (docs/model.md §7: 0.8329). At 4 m/s "
               f"an "
               f"inner node's Hertz impact peaks at {hcb['peak_force_N']:.0f} N (Hunt-Crossley) "
               f"in {1e3 * hcb['duration_s']:.3f} ms.\n")
    d = b["drag"]
    out += ["### Friction check (docs/model.md §11, `tethernet.calibration.drag()`)\n",
            table(["quantity", "expected", "ours", "ratio"],
                  [["breakaway pull", f"mu_s F_n = {d['mu_s_Fn']:.6g} N",
                    f"{d['breakaway_force_N']:.6g} N",
                    f"{d['breakaway_force_N'] / d['mu_s_Fn']:.5f}"],
                   ["sliding friction", f"mu_k F_n = {d['mu_k_Fn']:.6g} N",
                    f"{d['sliding_force_N']:.6g} N",
                    f"{d['sliding_force_N'] / d['mu_k_Fn']:.6f}"],
                   ["largest \\|F_t\\| / (mu F_n)", "<= 1", f"{d['max_friction_ratio']:.6f}",
                    "-"]]),
            ""]
    return out


def parameters(m) -> list[str]:
    """Section 7: what the parameters would have to be for the paper's first-impact force."""
    p, n = m["parameters"], m["node15"]
    if not p:
        return []
    p15, v015 = n["peak"], n["v0"]
    out = ["## 7. Parameter study (deliberately off the paper's parameters; used nowhere above)\n",
           "The paper divides \"the contact stiffness of the net nodes\" by 10 (docs/model.md "
           "§7). Read as the net nodes' Young's modulus divided by 10 inside Eq. 13 "
           "(`contact.net_stiffness_reading = \"young_modulus\"`, the default: E* of a net "
           "node on the aluminium cylinder 5.4 times lower, kbar 1.85 times higher than the "
           "other reading) or as kbar divided by 10 (`\"kbar\"`, this simulator's reading "
           "until 2026-12-17). Node 15's first impact, short captures to 1.83 s, Hunt-Crossley "
           "with friction:\n",
           table(["net_stiffness_reading", "node 15 peak (N)", "duration (ms)", "v0 (m/s)"],
                 [[f"`{a}`", f(b), ms(dd), f(v, 4)] for a, b, dd, v in p["readings"]]),
           "\nAnd with `contact.net_stiffness_factor` changed under the default reading "
           "(default 0.1):\n",
           table(["net_stiffness_factor", "node 15 peak (N)", "duration (ms)", "v0 (m/s)"],
                 [[f"{a:g}", f(b), ms(dd), f(v, 4)] for a, b, dd, v in p["factor"]])]
    if p["slope"] is not None:
        text = (f"\nThe peak grows as factor^{p['slope']:.2f} (Hertz: 0.4) and the impact "
                f"speed does not change; the paper's 1200 N is a factor of about "
                f"{p['factor_for_paper']:.2f}")
        if p["speed_for_paper"] is not None:
            text += (f", or, at 0.1, an impact speed of about {p['speed_for_paper']:.2f} m/s "
                     f"instead of {v015:.2f} m/s (peak ~ v0^1.2)")
        out.append(text + ".\n")
    out += [f"The impact bench at node 15's v0 ({f(v015, 4, 'm/s')}), Hunt-Crossley, "
            "alpha_c changed:\n",
            table(["alpha_c (s/m)", "peak force (N)", "restitution"],
                  [[f"{a:g}", f"{b:.1f}", f"{e:.4f}"] for a, b, e in p["alpha"]]),
            f"\nWithout damping (alpha_c = 0) the bench peaks at {p['undamped_peak']:.0f} N: "
            "the damping coefficient moves the peak by a few percent only, so the stiffness "
            "reading, not alpha_c, sets it. (The capture's "
            f"{f(p15, 4, 'N')} is a little above the bench at the same speed because the "
            "threads pull node 15 onto the face during the impact.)\n"]
    fz = p["faces"]
    if fz:
        out.append("The paper's Table 2 contact geometry (`contact.geometry = \"faces\"`, "
                   f"docs/model.md §6), capture to 2.0 s: status {fz['status']}, first contact "
                   f"{ft(fz['first_contact'], ' s', 4)}, {fz['at_195']} contacts at 1.95 s, at "
                   f"most {fz['most'][0]} at {ft(fz['most'][1], ' s', 4)} "
                   f"({fz['most_debris'][0]} of them node-debris): the contact geometry is not "
                   "what separates our lateral wave from the paper's 16 nodes.\n")
    return out


def footer(meta: Meta) -> list[str]:
    """How to regenerate the report, and the figures the study could not draw."""
    out = ["## Regenerating this report\n",
           "```bash\npython scripts/make_validation.py            # every run from scratch "
           "(runs/validation), writes docs/validation.md and docs/figures/\n"
           "python scripts/make_validation.py --resume   # keep the finished captures\n"
           "tethernet report --study runs/validation --docs docs   # the same, resuming\n```\n"]
    if meta.figure_warnings:
        out.append("Figures skipped in this study: " + "; ".join(meta.figure_warnings) + ".\n")
    return out


def render(m: dict[str, dict[str, Any]], outcomes: dict[str, str], meta: Meta) -> str:
    """The whole report: measurements ``m`` by measure function, ``outcomes`` by claim id."""
    blocks = (header(meta) + summary(m, outcomes) + deployment(m, meta.figures)
              + capture(m, meta.figures) + sensitivity(m) + cost(m, meta)
              + checks(m, meta.quick) + parameters(m) + footer(meta))
    return "\n".join(blocks) + "\n"


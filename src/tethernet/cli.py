"""The ``tethernet`` command."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import warnings
from pathlib import Path

from .model.scenario import ScenarioDeprecationWarning, ScenarioError, builtin_names, \
    builtin_path, load_scenario, parse_override
from .rundir import RunFolderError

_python_formatwarning = warnings.formatwarning


def _format_warning(message, category, filename, lineno, line=None) -> str:
    """A scenario deprecation as one line, ``warning: ...``, as the errors are written; any
    other warning as Python writes it."""
    if issubclass(category, ScenarioDeprecationWarning):
        return f"warning: {message}\n"
    return _python_formatwarning(message, category, filename, lineno, line)


def _progress_bar(total: float, enabled: bool):
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="s sim", bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s "
               "[{elapsed}<{remaining}]")

    def update(t: float) -> None:
        bar.n = min(t, total)
        bar.refresh()

    return update, bar.close


def _print_summary(summary: dict, stream=sys.stdout) -> None:
    ev = summary.get("events", {})

    def fmt(v, unit=""):
        return "-" if v is None else (f"{v:.4g}{unit}" if isinstance(v, float) else f"{v}{unit}")

    lines = [
        f"scenario        {summary.get('scenario')}  ({summary.get('status')})",
        f"simulated       {fmt(summary.get('simulated_time_s'), ' s')}",
        f"wall time       {fmt(summary.get('wall_time_s'), ' s')}  (compile "
        f"{fmt(summary.get('compile_time_s'), ' s')})",
        f"steps           {summary.get('steps_accepted')} accepted, "
        f"{summary.get('steps_rejected')} rejected, {summary.get('rhs_evaluations')} "
        "right-hand-side evaluations",
        f"energy balance  {fmt(summary.get('energy_balance_error'))} (relative)",
        f"momentum drift  {fmt(summary.get('momentum_drift'))}",
        f"contacts        {summary.get('contact_count')} in all, at most "
        f"{summary.get('max_simultaneous_contacts')} at once",
        f"events          first contact {fmt(ev.get('first_contact'), ' s')}, closure "
        f"{fmt(ev.get('closure'), ' s')}, re-opening {fmt(ev.get('reopen'), ' s')}",
    ]
    if ev.get("closing_started") is not None:
        lines.append(f"closing         started {fmt(ev.get('closing_started'), ' s')}, mouth "
                     f"closed {fmt(ev.get('mouth_closed'), ' s')}, locked "
                     f"{fmt(ev.get('closing_locked'), ' s')}")
    if summary.get("message"):
        lines.append(f"message         {summary['message']}")
    print("\n".join(lines), file=stream)


def _compile_reporter(variant: str, quiet: bool):
    """A ``compile_progress`` callback that prints to stderr: at once, where the cache does
    not hold the kernels of ``variant`` (a method, ``drivers.compile_plan.variant_name``) yet
    (before numba is imported), then the kernels as they compile (on one line on a terminal)
    and the total."""
    from .kernels import CACHE, compiled_marker

    marker = compiled_marker(variant)
    said = []
    if not quiet and (marker is None or not marker.exists()):
        print(f"compiling the {variant} kernels once, under a minute on 2 cores, less on more; "
              f"later runs load them from the cache ({CACHE.path or CACHE.hint})",
              file=sys.stderr, flush=True)
        said.append(True)
    tty = sys.stderr.isatty()

    def report(line: str) -> None:
        if quiet:
            return
        if line.startswith("compiling"):
            if not said:
                print(line, file=sys.stderr, flush=True)
        elif line.startswith("  "):
            if tty:
                print(f"\r{line.strip()}\033[K", end="", file=sys.stderr, flush=True)
        else:
            print(("\r" if tty else "") + line + ("\033[K" if tty else ""), file=sys.stderr,
                  flush=True)

    return report


def cmd_run(args) -> int:
    overrides = dict(parse_override(item) for item in args.set)
    scenario = load_scenario(args.scenario, overrides)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    from .drivers.compile_plan import variant_name

    # before the simulator's own imports (numba, scipy, h5py: about a second), so that a
    # first run says at once that it compiles
    compiling = _compile_reporter(
        variant_name(scenario.integrator.method, extended=scenario.is_extended(),
                     shaped=scenario.has_shapes()), args.quiet)
    from .results import NoSpaceError
    from .rundir import ANIMATION
    from .runner import IntegrationError, RunInterrupted, run

    update, close = _progress_bar(scenario.duration, sys.stderr.isatty() and not args.quiet)
    try:
        try:
            results = run(scenario, out=out, progress=update, force=args.force,
                          compile_progress=compiling)
        finally:
            close()  # before any message, so that the bar's line ends first
    except (IntegrationError, NoSpaceError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except RunInterrupted as exc:
        print(f"interrupted: {exc}", file=sys.stderr)
        return 128 + exc.signum
    print(f"results: {out / 'results.h5'}")
    _print_summary(results.summary)
    if args.figures:
        from .plots import standard_figures

        for path in standard_figures(results, out):
            print(f"figure: {path}")
        if scenario.debris:
            from .views import animate

            print(f"animation: {animate(results, out / ANIMATION, fps=12.0, speed=1.0)}")
    return 0


def cmd_compile(args) -> int:
    """Fill the kernels' cache for the chosen methods (a container image, a worker's start)."""
    from .kernels import CACHE
    from .drivers.compiled import compile_kernels

    from .drivers.compile_plan import variant_name

    methods = ["dopri5", "dopri5-rkc", "semi-implicit", "imex"] if "all" in args.method \
        else args.method
    # (extended, shaped): the paper's net, the capture system's model, that with the shapes
    models = ((False, False), (True, False), (True, True)) if args.extended else ((False, False),)
    for method in methods:
        for parallel in ((False, True) if args.parallel else (False,)):
            for extended, shaped in models:
                variant = variant_name(method, parallel, extended, shaped)
                seconds = compile_kernels(method, parallel, _compile_reporter(variant, False),
                                          extended, shaped)
                print(f"{variant}: ready ({seconds:.1f} s)")
    print(f"cache: {CACHE.path or CACHE.hint}")
    return 0


def cmd_scenarios(args) -> int:
    if args.show is not None:  # only the TOML on stdout, so that "> x.toml" is a scenario
        if args.show not in builtin_names():
            raise ScenarioError(f"--show {args.show!r} is not a built-in scenario; allowed: "
                                + ", ".join(builtin_names()))
        sys.stdout.write(builtin_path(args.show).read_text())
        return 0
    for name in builtin_names():
        print(f"{name:24s} {load_scenario(name).description}")
    return 0


def cmd_summary(args) -> int:
    from .results import load

    summary = load(args.results).summary
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    return 1 if args.strict and summary["status"] != "complete" else 0


def cmd_plot(args) -> int:
    from . import plots
    from .results import load

    if args.figure not in plots.FIGURES:
        raise ValueError(f"--figure {args.figure!r} is not a figure; allowed: "
                         f"{', '.join(sorted(plots.FIGURES))}")
    results = load(args.results)
    results.require_samples("plot")
    nodes = [int(v) for v in args.nodes.split(",")] if args.nodes else None
    out = Path(args.out) if args.out else Path(args.results).with_name(f"{args.figure}.png")
    path = plots.make_figure(args.figure, results, out, nodes=nodes)
    print(path)
    return 0


def cmd_impact(args) -> int:
    from .calibration import impact

    res = impact(args.model, args.speed, args.body, args.against, alpha_c=args.alpha_c)
    print(json.dumps(res, indent=2) if args.json else
          "\n".join(f"{k:22s} {v}" for k, v in res.items()))
    return 0


def cmd_drag(args) -> int:
    from .calibration import drag

    res = drag(args.friction, args.rate)
    print(json.dumps(res, indent=2) if args.json else
          "\n".join(f"{k:22s} {v}" for k, v in res.items()))
    return 0


def cmd_compare(args) -> int:
    from .compare import compare

    overrides = dict(parse_override(item) for item in args.set)
    result = compare(args.out, jobs=args.jobs, overrides=overrides,
                     sensitivity=not args.no_sensitivity, figures=not args.no_figures)
    for path in result["tables"]:
        print(f"table: {path}")
    for path in result.get("figures", []):
        print(f"figure: {path}")
    if "spread" in result:
        spread = ", ".join(f"{k[:-2]} {v:.3g} s" for k, v in result["spread"].items())
        print(f"sensitivity (spread of the events over rtol and norm): {spread}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    import typing

    from . import __version__
    from .model.scenario import ContactConfig

    # the choices from the scenario's own fields: the parser imports neither numba nor
    # matplotlib, so that every command starts at once
    hints = typing.get_type_hints(ContactConfig)
    normal_models, friction_models = typing.get_args(hints["normal"]), \
        typing.get_args(hints["friction"])

    p = argparse.ArgumentParser(prog="tethernet", description="Tether-net simulator for "
                                "space-debris capture (Botta, Sharf, Misra 2017 and beyond).")
    p.add_argument("--version", action="version", version=f"tethernet {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scenario (built-in name or TOML path)")
    r.add_argument("scenario")
    r.add_argument("--out", help="output folder (default runs/<scenario name>)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. net.nodes_per_side=11 (repeatable)")
    r.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                   help="write the run's standard figures beside the results (default on)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.add_argument("--force", action="store_true",
                   help="replace a run already in the output folder (its results, figures "
                        "and animation); without it such a folder is refused")
    r.set_defaults(func=cmd_run)

    k = sub.add_parser("compile", help="compile the kernels into the cache once (for a "
                       "container image or a worker's start-up)")
    k.add_argument("--method", nargs="+", default=["dopri5"],
                   choices=["dopri5", "dopri5-rkc", "semi-implicit", "imex", "all"])
    k.add_argument("--parallel", action="store_true",
                   help="also the variants on all cores (integrator.parallel)")
    k.add_argument("--extended", action="store_true",
                   help="also the variants for the capture system's model (moving bodies, "
                   "the closing mechanism, the tether; and with debris spheres, boxes and "
                   "meshes)")
    k.set_defaults(func=cmd_compile)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.add_argument("--show", metavar="NAME", help="also print that scenario's TOML")
    s.set_defaults(func=cmd_scenarios)

    m = sub.add_parser("summary", help="print a results file's figures")
    m.add_argument("results")
    m.add_argument("--json", action="store_true")
    m.add_argument("--strict", action="store_true",
                   help="exit 1 unless the run is complete (failed, interrupted, running)")
    m.set_defaults(func=cmd_summary)

    f = sub.add_parser("plot", help="make one of the paper's figures from a results file")
    f.add_argument("results")
    f.add_argument("--figure", required=True, help="a figure name (tethernet plot FILE "
                   "--figure help lists them)")
    f.add_argument("--out", help="image file (default beside the results)")
    f.add_argument("--nodes", help="comma-separated node numbers (paper numbering)")
    f.set_defaults(func=cmd_plot)

    c = sub.add_parser("compare", help="the paper's model comparison (Fig. 10) and the "
                       "sensitivity of its events")
    c.add_argument("--out", default="runs/compare", help="study folder (reruns resume there)")
    c.add_argument("--jobs", type=int, default=None, help="parallel runs (default: cores)")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a capture field in every run, e.g. duration=3")
    c.add_argument("--no-sensitivity", action="store_true",
                   help="skip the rtol / error-norm reruns of Hunt-Crossley with friction")
    c.add_argument("--no-figures", action="store_true")
    c.set_defaults(func=cmd_compare)

    i = sub.add_parser("impact", help="single-impact calibration bench")
    i.add_argument("--model", default="hunt_crossley", choices=sorted(normal_models))
    i.add_argument("--speed", type=float, default=1.0, help="approach speed, m/s")
    i.add_argument("--body", default="inner-node", choices=["inner-node", "corner-mass"])
    i.add_argument("--against", default="plane", choices=["plane", "sphere"])
    i.add_argument("--alpha-c", type=float, default=None, help="override alpha_c, s/m")
    i.add_argument("--json", action="store_true")
    i.set_defaults(func=cmd_impact)

    d = sub.add_parser("drag", help="friction calibration bench (a node dragged on the ground)")
    d.add_argument("--friction", default="bristle", choices=sorted(friction_models))
    d.add_argument("--rate", type=float, default=0.05, help="pull rate, N/s")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_drag)

    from .campaign.cli import add_cli as add_campaign_commands
    from .report import add_cli as add_report_command
    from .views.cli import add_cli as add_view_commands

    add_report_command(sub)
    add_view_commands(sub)
    add_campaign_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.formatwarning = _format_warning
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return code
    except (ScenarioError, ValueError, RunFolderError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # before or after a run's stepper (compiling, writing figures): nothing to keep
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. "tethernet run ... | head -1": stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell tool killed by the closed pipe

"""Campaigns: Monte Carlo dispersions and parameter sweeps of captures.

``tethernet campaign FILE.toml`` runs one capture per design point and writes one summary
table (netCDF and CSV); ``tethernet campaign-report DIR`` draws capture probability against
each parameter. From Python::

    from tethernet.campaign import load_campaign, run_campaign
    result = run_campaign(load_campaign("capture-dispersion"), out="runs/disp")

Campaign file
-------------
::

    name = "capture-dispersion"          # default output folder runs/campaigns/<name>
    description = "..."
    scenario = "capture"                 # built-in scenario, or a TOML path (relative to
                                         # this file)
    runs = 64                            # design points of the sampled parameters
    seed = 2017                          # root seed: same seed, same samples, same table
    design = "sobol"                     # monte_carlo | latin_hypercube | sobol | grid

    [overrides]                          # fixed in every run (dotted scenario keys)
    duration = 8.0
    contact.friction = "none"

    [[parameters]]                       # one table per varied quantity
    key = "debris.0.center[0]"           # a dotted scenario key; [i] = one vector component
    name = "lateral_offset"              # column name in the table (default: the key)
    label = "lateral offset of the debris (m)"   # axis label in the report
    distribution = "uniform"             # uniform: low, high
    low = -0.5
    high = 0.5

    [[parameters]]
    key = "initial.corner_mass_velocity"
    apply = "scale"                      # value (default) | scale (x base) | offset (+ base)
    distribution = "normal"              # normal: mean, std, optional truncation low/high
    mean = 1.0
    std = 0.05
    low = 0.85
    high = 1.15

    [[parameters]]
    key = "contact.normal"
    values = ["hunt_crossley", "lee_wang"]   # a grid factor (distribution = "grid")

Parameters
~~~~~~~~~~
``key``
    Any scenario key, as ``tethernet run --set`` takes it: ``duration``, ``contact.normal``,
    ``debris.0.center`` (list entries by index). Vector-valued keys take three forms:

    * one component: ``key = "debris.0.center[0]"`` and a scalar distribution (the lateral
      offset of the debris);
    * every component: ``key = "debris.0.center"`` with ``low``/``high`` (or ``mean``/``std``)
      given as lists, one number per component (a scalar among lists is broadcast); each
      component becomes a parameter (and a column) ``NAME[i]``; a component with
      ``low == high`` (or ``std = 0``) stays fixed;
    * the whole vector scaled: ``apply = "scale"`` with a scalar distribution multiplies it
      (the corner masses' shooting speed, their direction kept).
``distribution``
    ``uniform`` (``low``, ``high``); ``normal`` (``mean``, ``std``, optional ``low``/``high``:
    a truncated normal); ``choice`` (``values``: drawn by the design, one of them per run);
    ``grid`` (``values``; implied by ``values`` alone): every value runs, crossed with the
    other grid parameters (full factorial) and with every design point of the sampled ones.
``apply``
    ``value`` (the sample is the value), ``scale`` (base value x sample), ``offset`` (base
    value + sample); the base value is the base scenario's after the ``[overrides]``.

Runs: ``runs x (product of the grid parameters' value counts)``, numbered ``sample *
combinations + combination``; with only grid parameters leave ``runs`` out. Every key is
checked before any run by loading the base scenario with sample values (a misspelt key, a
string for a number, an unknown model: a clear error naming the parameter); a sample that is
invalid only for some draws (e.g. a normal radius drawn negative) is a failed run in the
table (status ``ScenarioError``), and the campaign goes on.

Large nets: each run writes its results file to a temporary folder (deleted unless
``--keep-runs``); ``output.record = ["node_position", "thread_tension"]`` in ``[overrides]``
writes only what the metrics need (``node_position`` is required; without ``thread_tension``
the peak tension is nan).

Designs: see :mod:`tethernet.campaign.design`; metrics: :mod:`tethernet.campaign.metrics`;
the table: :mod:`tethernet.campaign.table`; running and resuming:
:mod:`tethernet.campaign.execute`.
"""

import importlib

# the names below, each from its module on first use: the command line registers the campaign
# commands (campaign/cli.py) without importing the executors and designs (scipy, xarray)
_EXPORTS = {"Campaign": "spec", "CampaignError": "spec", "builtin_campaigns": "spec",
            "load_campaign": "spec", "enclosure": "metrics", "run_campaign": "execute"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)

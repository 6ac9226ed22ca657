"""tethernet: lumped-parameter tether-net simulation for active space-debris removal.

Implements Botta, Sharf and Misra, "Contact dynamics modeling and simulation of tether nets
for space-debris capture", J. Guidance, Control, and Dynamics 40(1), 2017.

>>> import tethernet
>>> r = tethernet.run("deployment", overrides={"duration": 0.5}, out="runs/demo")
>>> r.node_position.shape   # (samples, nodes, 3), m
"""

__version__ = "0.1.0"

# the public names, each imported from its module on first use: ``import tethernet`` (and the
# command line's start) loads neither numba, h5py nor the plotting or campaign modules
_PUBLIC = {"Scenario": "model.scenario", "ScenarioError": "model.scenario",
           "load_scenario": "model.scenario", "Results": "results", "load": "results",
           "IntegrationError": "runner", "RunInterrupted": "runner", "run": "runner"}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    raise AttributeError(f"module 'tethernet' has no attribute {name!r}")

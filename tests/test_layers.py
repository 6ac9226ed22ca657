"""The package's layers, read from the sources (``ast``) and from a fresh interpreter:

* ``tethernet/kernels/`` (compiled code) imports only the standard library, numpy, numba and
  ``tethernet.kernels`` itself;
* ``tethernet/model/`` (scenario, net, system, output catalogue) imports nothing from the
  user layer (running, results files, figures, command line, campaigns, reports);
* ``import tethernet`` and the scenario's validation load none of the heavy or optional
  packages, and the command line's parser neither numba nor the plotting libraries.

Every import counts, also those inside functions.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "tethernet"

# the modules and packages of tethernet above the model: they may use the model, not the
# reverse
USER_LAYER = ("runner", "reference", "results", "rundir", "precheck", "cli", "__main__",
              "plots", "views", "campaign", "report", "compare", "benches", "calibration")

KERNEL_DEPENDENCIES = ("numpy", "numba")


def module_name(path: Path) -> str:
    """``tethernet.kernels.dopri`` for ``src/tethernet/kernels/dopri.py`` (a package's
    ``__init__.py`` is the package)."""
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``, relative ones resolved;
    ``from package import name`` counts as ``package.name`` (a submodule or an attribute of
    the package: either way the package is what is imported from)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module
            found.extend((node.lineno, f"{module}.{alias.name}") for alias in node.names)
    return found


def sources(folder: str) -> list[Path]:
    return sorted((PACKAGE / folder).rglob("*.py"))


def ids(paths: list[Path]) -> list[str]:
    return [str(p.relative_to(PACKAGE)) for p in paths]


def kernel_import_allowed(module: str) -> bool:
    top = module.split(".")[0]
    if top == "tethernet":
        return module == "tethernet.kernels" or module.startswith("tethernet.kernels.")
    return top in sys.stdlib_module_names or top in KERNEL_DEPENDENCIES or top == "__future__"


def user_layer_module(module: str) -> bool:
    parts = module.split(".")
    return parts[0] == "tethernet" and len(parts) > 1 and parts[1] in USER_LAYER


@pytest.mark.parametrize("path", sources("kernels"), ids=ids(sources("kernels")))
def test_kernels_import_only_stdlib_numpy_numba_and_kernels(path):
    bad = [f"line {line}: {module}" for line, module in imported_modules(path)
           if not kernel_import_allowed(module)]
    assert not bad, f"{path.relative_to(PACKAGE)} imports outside the kernels' layer: {bad}"


@pytest.mark.parametrize("path", sources("model"), ids=ids(sources("model")))
def test_model_imports_nothing_from_the_user_layer(path):
    bad = [f"line {line}: {module}" for line, module in imported_modules(path)
           if user_layer_module(module)]
    assert not bad, f"{path.relative_to(PACKAGE)} imports from the user layer: {bad}"


def test_the_rules_see_relative_and_late_imports(tmp_path, monkeypatch):
    """The checks above resolve ``from .. import x`` and find imports inside functions."""
    fake = tmp_path / "tethernet" / "kernels" / "sub"
    fake.mkdir(parents=True)
    (fake / "mod.py").write_text("import math\nfrom . import a\nfrom ... import results\n"
                                 "def f():\n    from ..state import System\n")
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    assert [m for _, m in imported_modules(fake / "mod.py")] == [
        "math", "tethernet.kernels.sub.a", "tethernet.results", "tethernet.kernels.state.System"]
    assert not kernel_import_allowed("tethernet.results")
    assert kernel_import_allowed("tethernet.kernels.state.System")
    assert user_layer_module("tethernet.results") and not user_layer_module("tethernet.kernels")


def modules_after(code: str) -> set[str]:
    """The modules loaded by a fresh interpreter (this checkout's ``src`` first on the path)
    after running ``code``."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])])}
    probe = (f"{code}\nimport json, sys, tethernet\n"
             "print(json.dumps([tethernet.__file__, sorted(sys.modules)]))")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    origin, modules = json.loads(p.stdout.splitlines()[-1])
    assert Path(origin).resolve() == (PACKAGE / "__init__.py").resolve()
    return set(modules)


def loaded(modules: set[str], names) -> list[str]:
    return sorted(m for m in modules if any(m == n or m.startswith(n + ".") for n in names))


HEAVY = ("numpy", "numba", "h5py", "scipy", "matplotlib", "xarray", "dask", "distributed",
         "tqdm", "plotly", "meshio")


def test_import_tethernet_loads_nothing_heavy():
    """``import tethernet`` loads its public names on first use only: no numerical,
    plotting or campaign package, no submodule of its own."""
    modules = modules_after("import tethernet")
    assert not loaded(modules, HEAVY)
    assert sorted(m for m in modules if m.startswith("tethernet.")) == []


def test_scenario_validation_loads_no_kernels_nor_results():
    """Validating a scenario (the first thing every command does) loads neither numba, the
    kernels, the results file's code (h5py) nor the plotting or campaign modules."""
    modules = modules_after("from tethernet.model.scenario import load_scenario\n"
                            "load_scenario('capture')")
    assert not loaded(modules, ("numba", "h5py", "scipy", "matplotlib", "xarray", "dask",
                                "distributed"))
    assert not loaded(modules, [f"tethernet.{m}" for m in (*USER_LAYER, "kernels")])


def test_command_line_parser_loads_no_numba_nor_plotting():
    """The command line's parser is built without numba, h5py or matplotlib, so that every
    command starts at once (cli.build_parser)."""
    modules = modules_after("from tethernet.cli import build_parser\nbuild_parser()")
    assert not loaded(modules, ("numba", "h5py", "matplotlib", "dask", "distributed",
                                "tethernet.kernels", "tethernet.plots"))
    # registering the campaign commands imports none of the campaigns' executors or designs
    assert not loaded(modules, ("scipy", "xarray", "tethernet.campaign.execute",
                                "tethernet.campaign.design"))


def test_a_run_without_figures_loads_no_plotting_even_into_a_used_folder(tmp_path):
    """``tethernet run ... --no-figures`` draws nothing and imports no matplotlib, also when
    ``--force`` replaces a finished run's files (whose figure names it needs)."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "results.h5").write_bytes(b"")
    (out / "snapshots.png").write_bytes(b"")
    modules = modules_after(
        "from tethernet.cli import main\n"
        f"main(['run', 'deployment', '--set', 'duration=0.01', '--no-figures', '-q', '--force', "
        f"'--out', {str(out)!r}])")
    assert not loaded(modules, ("matplotlib", "tethernet.plots", "tethernet.views.movie",
                                "tethernet.views.viewer", "tethernet.views.export"))
    assert not (out / "snapshots.png").exists()


def test_a_first_run_says_it_compiles_before_the_simulators_imports(tmp_path):
    """``tethernet run`` prints that it compiles before it imports numba, scipy or h5py
    (about a second), so that a cold start says so at once (0.4 s here, 1.4 s before): the
    message is printed by ``cli._compile_reporter``, which here, with an empty cache, records
    what is loaded and stops the command."""
    modules = modules_after(
        "import os, sys\n"
        f"os.environ['TETHERNET_CACHE_DIR'] = {str(tmp_path / 'cache')!r}\n"
        "from tethernet import cli\n"
        "reporter = cli._compile_reporter\n"
        "def stop(*args):\n"
        "    reporter(*args)\n"
        "    import json, tethernet\n"
        "    print(json.dumps([tethernet.__file__, sorted(sys.modules)]))\n"
        "    sys.exit(0)\n"
        "cli._compile_reporter = stop\n"
        f"cli.main(['run', 'deployment', '--no-figures', '--out', {str(tmp_path / 'r')!r}])")
    assert not loaded(modules, ("numba", "scipy", "h5py", "matplotlib", "tethernet.runner"))

"""Campaign files: a base scenario, the parameters that vary, their distributions and the design.

A campaign file is TOML (see the package docstring of :mod:`tethernet.campaign` for the full
syntax). Everything is checked before any run starts: an unknown field, a wrong type, a bad
distribution or a parameter key the base scenario does not have raises :class:`CampaignError`
with one line naming the file and the field. Each varied key is checked by loading the base
scenario with sample values of it (the scenario's own validation, :func:`load_scenario`), so a
misspelt key or a value of the wrong type is reported up front; a sample that is out of range
only for some draws (a radius drawn negative) is left to the run, which records the error.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..model.scenario import ScenarioError, builtin_names, load_scenario, migrate_key


class CampaignError(ScenarioError):
    """A campaign field is missing, unknown, of the wrong type or inconsistent."""


DESIGNS = ("monte_carlo", "latin_hypercube", "sobol", "grid")
SAMPLED = ("uniform", "normal", "choice")
DISTRIBUTIONS = (*SAMPLED, "grid")
APPLY = ("value", "scale", "offset")
TOP_FIELDS = ("name", "description", "scenario", "runs", "seed", "design", "overrides",
              "parameters")
PARAMETER_FIELDS = ("key", "name", "label", "distribution", "low", "high", "mean", "std",
                    "values", "apply")
# table columns a parameter name may not take
RESERVED = ("run", "sample", "status", "error", "overrides")

_KEY = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*|\d+)(\.([A-Za-z_][A-Za-z0-9_]*|\d+))*(\[(\d+)\])?$")


@dataclass(frozen=True)
class Parameter:
    """One varied scalar (or, for ``values`` lists and ``apply = "scale"``, whole) quantity.

    ``key`` is the dotted scenario key, ``index`` the vector component (``key[index]``) or
    None. ``apply``: ``value`` sets the sample, ``scale`` multiplies the base value by it,
    ``offset`` adds it to the base value.
    """

    name: str
    key: str
    index: int | None
    distribution: str
    label: str
    apply: str = "value"
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple = ()

    @property
    def sampled(self) -> bool:
        return self.distribution in SAMPLED

    @property
    def numeric(self) -> bool:
        """Whether the parameter's samples are numbers (for binning and scatter plots)."""
        if self.distribution in ("uniform", "normal"):
            return True
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.values)

    def ppf(self, u: float):
        """The sample at unit-interval coordinate ``u`` (inverse CDF)."""
        if self.distribution == "uniform":
            return float(self.low + u * (self.high - self.low))
        if self.distribution == "normal":
            if self.std == 0.0:
                return float(self.mean)
            from scipy import stats

            eps = 1e-12
            u = min(max(u, eps), 1.0 - eps)
            if self.low is None and self.high is None:
                return float(stats.norm.ppf(u, loc=self.mean, scale=self.std))
            a = -math.inf if self.low is None else (self.low - self.mean) / self.std
            b = math.inf if self.high is None else (self.high - self.mean) / self.std
            x = float(stats.truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std))
            lo = -math.inf if self.low is None else self.low
            hi = math.inf if self.high is None else self.high
            return min(max(x, lo), hi)
        if self.distribution == "choice":
            k = min(int(u * len(self.values)), len(self.values) - 1)
            return copy.deepcopy(self.values[k])
        raise ValueError(f"{self.name}: a grid parameter is not sampled")

    def candidates(self) -> list:
        """Values tried, in order, to check the key before any run (see the module doc)."""
        if self.distribution in ("choice", "grid"):
            return list(self.values)
        if self.distribution == "uniform":
            return [self.ppf(u) for u in (0.5, 0.0, 1.0, 0.25, 0.75)]
        return [self.ppf(u) for u in (0.5, 0.16, 0.84, 0.02, 0.98)]

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "key": self.key, "index": self.index,
               "distribution": self.distribution, "label": self.label, "apply": self.apply}
        for k in ("low", "high", "mean", "std"):
            if getattr(self, k) is not None:
                out[k] = getattr(self, k)
        if self.values:
            out["values"] = list(self.values)
        return out


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: see :func:`load_campaign`."""

    name: str
    description: str
    scenario: str                      # the base scenario as written (name or path)
    base: dict                         # the base scenario, resolved (all fields)
    overrides: dict                    # fixed overrides of every run (dotted keys)
    runs: int                          # design points of the sampled parameters
    seed: int | None
    design: str
    parameters: tuple[Parameter, ...]
    source: str = "<dict>"
    text: str = ""
    base_values: dict = field(default_factory=dict)  # key -> base value after the overrides

    @property
    def sampled(self) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if p.sampled)

    @property
    def grid(self) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if not p.sampled)

    @property
    def combinations(self) -> int:
        return math.prod(len(p.values) for p in self.grid)

    @property
    def total_runs(self) -> int:
        return self.runs * self.combinations

    def identity(self) -> dict[str, Any]:
        """What must not change for a campaign folder to be resumed."""
        return {"base": self.base, "overrides": self.overrides, "runs": self.runs,
                "seed": self.seed, "design": self.design,
                "parameters": [p.to_dict() for p in self.parameters]}


# -- loading -------------------------------------------------------------------------------

def builtin_campaigns() -> list[str]:
    """Names of the campaign files shipped with the package."""
    root = resources.files("tethernet") / "campaigns"
    if not root.is_dir():
        return []
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def builtin_campaign_path(name: str):
    return resources.files("tethernet") / "campaigns" / f"{name}.toml"


def flatten(data: dict, prefix: str = "") -> dict[str, Any]:
    """``{"contact": {"friction": "none"}}`` -> ``{"contact.friction": "none"}``."""
    out = {}
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(flatten(v, f"{key}."))
        else:
            out[key] = v
    return out


def get_path(data, key: str):
    """The value at dotted ``key`` of a nested dict/list, or raise KeyError naming the part."""
    node = data
    parts = key.split(".")
    for depth, part in enumerate(parts):
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise KeyError(f"{where} is not an index of the list (0..{len(node) - 1})")
            node = node[int(part)]
        elif isinstance(node, dict):
            if part not in node:
                raise KeyError(f"{where} is not a field of the scenario")
            node = node[part]
        else:
            raise KeyError(f"{where}: {'.'.join(parts[:depth])} is not a table or a list")
    return node


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _kind(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if _is_number(v):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    return type(v).__name__


def _resolve_scenario(scenario: str, base_dir: Path | None, where: str) -> str | Path:
    if scenario in builtin_names():
        return scenario
    for candidate in ([base_dir / scenario] if base_dir else []) + [Path(scenario)]:
        if candidate.is_file():
            return candidate
    looked = f" (looked beside the campaign file, in {base_dir}, and in the working folder)" \
        if base_dir else ""
    raise CampaignError(f"{where}: scenario = {scenario!r} is neither a built-in scenario ("
                        + ", ".join(builtin_names()) + f") nor a TOML file{looked}")


def load_campaign(source: str | Path | dict, base_dir: str | Path | None = None) -> Campaign:
    """Load and validate a campaign from a built-in name, a TOML path or a dict.

    ``base_dir``: where a relative ``scenario`` path is looked for (default: beside the file).

    Raises
    ------
    CampaignError
        On any bad field, before any run starts.
    """
    text = ""
    if isinstance(source, dict):
        data, where = copy.deepcopy(source), "campaign"
    else:
        src = str(source)
        if src in builtin_campaigns() and not Path(src).is_file():
            text = builtin_campaign_path(src).read_text()
            where = f"campaign {src!r}"
        else:
            path = Path(src)
            if not path.is_file():
                raise CampaignError(f"campaign {src!r} is neither a built-in campaign ("
                                    + ", ".join(builtin_campaigns()) + ") nor a TOML file")
            text = path.read_text()
            where = str(path)
            if base_dir is None:
                base_dir = path.parent
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CampaignError(f"{where}: invalid TOML: {exc}") from exc
    default_name = "campaign" if isinstance(source, dict) else Path(str(source)).stem
    return from_dict(data, where, Path(base_dir) if base_dir is not None else None, text,
                     default_name)


def _err(where: str, msg: str) -> CampaignError:
    return CampaignError(f"{where}: {msg}")


def from_dict(data: dict, where: str = "campaign", base_dir: Path | None = None,
              text: str = "", default_name: str = "campaign") -> Campaign:
    """Build and validate a campaign from a TOML-like dictionary (see :func:`load_campaign`)."""
    for key in data:
        if key not in TOP_FIELDS:
            raise _err(where, f"{key} is not a known field; allowed: " + ", ".join(TOP_FIELDS))
    name = data.get("name", default_name)
    description = data.get("description", "")
    for k, v in (("name", name), ("description", description)):
        if not isinstance(v, str):
            raise _err(where, f"{k} = {v!r} is not allowed: expected a string")
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        raise _err(where, f"name = {name!r} is not allowed: expected letters, digits, '_', "
                          "'-' or '.' (it names the default output folder)")
    if "scenario" not in data:
        raise _err(where, "scenario is missing: the base scenario (a built-in name, e.g. "
                          "\"capture\", or a TOML path)")
    scenario = data["scenario"]
    if not isinstance(scenario, str):
        raise _err(where, f"scenario = {scenario!r} is not allowed: expected a string")
    design = data.get("design", "monte_carlo")
    if design not in DESIGNS:
        raise _err(where, f"design = {design!r} is not allowed: expected one of "
                          + ", ".join(repr(d) for d in DESIGNS))
    overrides = data.get("overrides", {})
    if not isinstance(overrides, dict):
        raise _err(where, f"overrides = {overrides!r} is not allowed: expected a table of "
                          "scenario keys, e.g. overrides = {{ duration = 2.0 }}")
    overrides = flatten(overrides)

    base_source = _resolve_scenario(scenario, base_dir, where)
    try:
        base = load_scenario(base_source).to_dict()
    except ScenarioError as exc:
        raise _err(where, f"scenario = {scenario!r}: {exc}") from exc
    try:
        fixed = load_scenario(base, overrides).to_dict()
    except ScenarioError as exc:
        raise _err(where, f"overrides: {exc}") from exc

    record = fixed.get("output", {}).get("record", ["all"])
    if "all" not in record and "node_position" not in record:
        raise _err(where, f"output.record = {record!r} is not allowed in a campaign: the capture "
                          "metrics need \"node_position\" (add it; \"thread_tension\" too for "
                          "the peak tension)")

    raw_params = data.get("parameters", [])
    if not isinstance(raw_params, list) or not all(isinstance(p, dict) for p in raw_params):
        raise _err(where, "parameters is not allowed as written: expected [[parameters]] "
                          "tables, each with a key and a distribution")
    if not raw_params:
        raise _err(where, "parameters is missing: add at least one [[parameters]] table")
    params: list[Parameter] = []
    base_values: dict[str, Any] = {}
    for k, raw in enumerate(raw_params):
        params.extend(_parameters(raw, f"parameters[{k}]", where, fixed, base_values))
    _check_unique(params, where)

    sampled = [p for p in params if p.sampled]
    if design == "grid" and sampled:
        raise _err(where, f"design = 'grid' needs every parameter to be a list of values; "
                          f"{sampled[0].name} has distribution = {sampled[0].distribution!r}")
    if "runs" in data:
        runs = data["runs"]
        if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
            raise _err(where, f"runs = {runs!r} is not allowed: expected an integer >= 1")
        if not sampled and runs != 1:
            raise _err(where, f"runs = {runs} is not allowed: with only lists of values (a "
                              "grid), every combination runs once (the simulation is "
                              "deterministic); leave runs out")
    elif sampled:
        raise _err(where, "runs is missing: the number of samples of the sampled parameters")
    else:
        runs = 1
    seed = data.get("seed")
    if sampled and seed is None:
        raise _err(where, "seed is missing: the root seed of the sampling (an integer >= 0)")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise _err(where, f"seed = {seed!r} is not allowed: expected an integer >= 0")

    campaign = Campaign(name=name, description=description, scenario=scenario, base=base,
                        overrides=overrides, runs=runs, seed=seed, design=design,
                        parameters=tuple(params), source=where, text=text,
                        base_values=base_values)
    _check_keys(campaign, where)
    return campaign


def _number(raw: dict, name: str, path: str, where: str, allow_list: bool):
    v = raw[name]
    if allow_list and isinstance(v, list):
        if not v or not all(_is_number(x) and math.isfinite(x) for x in v):
            raise _err(where, f"{path}.{name} = {v!r} is not allowed: expected finite numbers")
        return [float(x) for x in v]
    if not _is_number(v) or not math.isfinite(v):
        raise _err(where, f"{path}.{name} = {v!r} is not allowed: expected a finite number"
                          + (" or a list of them (one per component)" if allow_list else ""))
    return float(v)


def _parameters(raw: dict, path: str, where: str, fixed: dict,
                base_values: dict) -> list[Parameter]:
    """The Parameter(s) of one [[parameters]] table (a per-component spec gives several)."""
    for key in raw:
        if key not in PARAMETER_FIELDS:
            raise _err(where, f"{path}.{key} is not a known field; allowed: "
                              + ", ".join(PARAMETER_FIELDS))
    if "key" not in raw:
        raise _err(where, f"{path}.key is missing: the scenario key to vary, e.g. "
                          "\"debris.0.center[0]\"")
    full_key = raw["key"]
    if not isinstance(full_key, str) or not _KEY.match(full_key):
        raise _err(where, f"{path}.key = {full_key!r} is not allowed: expected a dotted scenario "
                          "key, optionally with a component, e.g. \"contact.normal\" or "
                          "\"debris.0.center[0]\"")
    m = re.match(r"^(.*)\[(\d+)\]$", full_key)
    key, index = (m.group(1), int(m.group(2))) if m else (full_key, None)
    key = migrate_key(key)  # integrator.rtol of earlier versions: integrator.dopri5.rtol
    pname = raw.get("name", full_key)
    label = raw.get("label", pname)
    for k, v in (("name", pname), ("label", label)):
        if not isinstance(v, str) or not v:
            raise _err(where, f"{path}.{k} = {v!r} is not allowed: expected a string")
    if pname in RESERVED or "/" in pname:
        raise _err(where, f"{path}.name = {pname!r} is not allowed: it is a column of the "
                          "table (or has '/'); choose another name")
    apply = raw.get("apply", "value")
    if apply not in APPLY:
        raise _err(where, f"{path}.apply = {apply!r} is not allowed: expected one of "
                          + ", ".join(repr(a) for a in APPLY))
    has_values = "values" in raw
    distribution = raw.get("distribution", "grid" if has_values else None)
    if distribution is None:
        raise _err(where, f"{path}.distribution is missing: expected one of "
                          + ", ".join(repr(d) for d in DISTRIBUTIONS)
                          + " (or give values = [...] for a grid)")
    if distribution not in DISTRIBUTIONS:
        raise _err(where, f"{path}.distribution = {distribution!r} is not allowed: expected "
                          "one of " + ", ".join(repr(d) for d in DISTRIBUTIONS))
    needs = {"uniform": ("low", "high"), "normal": ("mean", "std"),
             "choice": ("values",), "grid": ("values",)}[distribution]
    allowed = {"uniform": ("low", "high"), "normal": ("mean", "std", "low", "high"),
               "choice": ("values",), "grid": ("values",)}[distribution]
    for k in needs:
        if k not in raw:
            raise _err(where, f"{path}.{k} is missing: distribution = {distribution!r} needs "
                              + " and ".join(needs))
    for k in ("low", "high", "mean", "std", "values"):
        if k in raw and k not in allowed:
            raise _err(where, f"{path}.{k} is not allowed with distribution = "
                              f"{distribution!r} (it takes " + ", ".join(allowed) + ")")

    # the base value, needed for components, scale and offset
    base_value = None
    if index is not None or apply != "value":
        try:
            base_value = get_path(fixed, key)
        except KeyError as exc:
            raise _err(where, f"{path}.key = {full_key!r}: {exc.args[0]}") from None
        base_values[key] = copy.deepcopy(base_value)
        vector = isinstance(base_value, list)
        if index is not None:
            if not vector or not all(_is_number(x) for x in base_value):
                raise _err(where, f"{path}.key = {full_key!r}: {key} is not a vector of "
                                  f"numbers (it is {base_value!r}); leave out [{index}]")
            if index >= len(base_value):
                raise _err(where, f"{path}.key = {full_key!r}: {key} has {len(base_value)} "
                                  f"components (0..{len(base_value) - 1})")
        target = base_value[index] if index is not None else base_value
        if apply != "value" and not (_is_number(target) or (
                isinstance(target, list) and target and all(_is_number(x) for x in target))):
            raise _err(where, f"{path}.apply = {apply!r} needs a numeric base value; {full_key}"
                              f" is {target!r}")

    if distribution in ("choice", "grid"):
        values = raw["values"]
        if not isinstance(values, list) or not values:
            raise _err(where, f"{path}.values = {values!r} is not allowed: expected a non-empty "
                              "list")
        kinds = {_kind(v) for v in values}
        if len(kinds) > 1:
            raise _err(where, f"{path}.values = {values!r} is not allowed: mixes "
                              + " and ".join(sorted(kinds)))
        if apply != "value" and kinds != {"number"}:
            raise _err(where, f"{path}.apply = {apply!r} needs numeric values")
        if len({repr(v) for v in values}) != len(values):
            raise _err(where, f"{path}.values = {values!r} is not allowed: a value repeats")
        return [Parameter(pname, key, index, distribution, label, apply,
                          values=tuple(values))]

    nums = {k: _number(raw, k, path, where, allow_list=True) for k in allowed if k in raw}
    lists = {k: v for k, v in nums.items() if isinstance(v, list)}
    if lists:
        if index is not None:
            raise _err(where, f"{path}: per-component lists ({', '.join(lists)}) need the whole "
                              f"vector as key ({key!r}, not {full_key!r})")
        try:
            base_value = get_path(fixed, key)
        except KeyError as exc:
            raise _err(where, f"{path}.key = {full_key!r}: {exc.args[0]}") from None
        if not isinstance(base_value, list) or not all(_is_number(x) for x in base_value):
            raise _err(where, f"{path}: per-component lists need a vector key; {key} is "
                              f"{base_value!r}")
        base_values[key] = copy.deepcopy(base_value)
        n = len(base_value)
        for k, v in lists.items():
            if len(v) != n:
                raise _err(where, f"{path}.{k} = {v!r} is not allowed: expected {n} numbers, "
                                  f"one per component of {key}")
        out = []
        for i in range(n):
            comp = {k: (v[i] if isinstance(v, list) else v) for k, v in nums.items()}
            out.append(_numeric_parameter(f"{pname}[{i}]", key, i, distribution,
                                          f"{label}[{i}]", apply, comp, f"{path}[{i}]", where))
        return out
    if index is None and apply in ("value", "offset"):
        try:
            bv = get_path(fixed, key)
        except KeyError:
            bv = None
        if isinstance(bv, list):
            raise _err(where, f"{path}.key = {full_key!r} is a vector of {len(bv)}: vary one "
                              f"component ({key}[0], ...), give low/high (or mean/std) as lists "
                              "of one number per component, or use apply = \"scale\"")
    return [_numeric_parameter(pname, key, index, distribution, label, apply, nums, path,
                               where)]


def _numeric_parameter(name, key, index, distribution, label, apply, nums, path, where):
    low, high = nums.get("low"), nums.get("high")
    if distribution == "uniform":
        if low > high:
            raise _err(where, f"{path}.low = {low} is not allowed: expected low <= high "
                              f"({high})")
        return Parameter(name, key, index, distribution, label, apply, low=low, high=high)
    mean, std = nums["mean"], nums["std"]
    if std < 0:
        raise _err(where, f"{path}.std = {std} is not allowed: expected a number >= 0")
    if low is not None and high is not None and low >= high:
        raise _err(where, f"{path}.low = {low} is not allowed: expected low < high ({high})")
    if std == 0 and ((low is not None and mean < low) or (high is not None and mean > high)):
        raise _err(where, f"{path}.mean = {mean} lies outside the truncation with std = 0")
    return Parameter(name, key, index, distribution, label, apply, low=low, high=high,
                     mean=mean, std=std)


def _check_unique(params: list[Parameter], where: str) -> None:
    names = set()
    whole, parts = {}, {}
    for p in params:
        if p.name in names:
            raise _err(where, f"parameter name {p.name!r} appears twice; give one of them "
                              "another name = ...")
        names.add(p.name)
        if p.index is None:
            if p.key in whole:
                raise _err(where, f"{p.key} is varied twice ({whole[p.key]} and {p.name})")
            if p.key in parts:
                raise _err(where, f"{p.key} is varied as a whole ({p.name}) and by component "
                                  f"({parts[p.key]})")
            whole[p.key] = p.name
        else:
            if p.key in whole:
                raise _err(where, f"{p.key} is varied as a whole ({whole[p.key]}) and by "
                                  f"component ({p.name})")
            if (p.key, p.index) in parts:
                raise _err(where, f"{p.key}[{p.index}] is varied twice")
            parts[(p.key, p.index)] = p.name
            parts[p.key] = p.name


def run_overrides(campaign: Campaign, values: dict[str, Any]) -> dict[str, Any]:
    """The scenario overrides of one run: the fixed overrides, then each parameter's value.

    Parameters missing from ``values`` keep their base value.
    """
    ov = dict(campaign.overrides)
    vectors: dict[str, list] = {}
    for p in campaign.parameters:
        if p.name not in values:
            continue
        v = values[p.name]
        if p.index is None:
            if p.apply == "value":
                ov[p.key] = copy.deepcopy(v)
            else:
                b = campaign.base_values[p.key]
                ov[p.key] = ([_apply(p.apply, x, v) for x in b] if isinstance(b, list)
                             else _apply(p.apply, b, v))
        else:
            vec = vectors.setdefault(p.key, list(campaign.base_values[p.key]))
            vec[p.index] = v if p.apply == "value" else _apply(p.apply, vec[p.index], v)
            ov[p.key] = vec
    return ov


def _apply(how: str, base, v):
    return base * v if how == "scale" else base + v


def _check_keys(campaign: Campaign, where: str) -> None:
    """Load the base scenario with sample values of each parameter (see the module doc)."""
    for k, p in enumerate(campaign.parameters):
        first = None
        ok = False
        for value in p.candidates():
            try:
                load_scenario(campaign.base, run_overrides(campaign, {p.name: value}))
                ok = True
            except ScenarioError as exc:
                if not p.sampled or p.distribution == "choice":
                    raise _err(where, f"parameter {p.name} ({p.key}), value {value!r}: "
                                      f"{exc}") from exc
                first = first or exc
                continue
            if p.sampled and p.distribution != "choice":
                break
        if not ok:
            raise _err(where, f"parameter {p.name} ({p.key}): no sample loads; e.g. "
                              f"{first}") from first

"""``scripts/result_hashes.py``, the tool of the proofs that a change changes no result
(docs/notes.md): it hashes every dataset of a results file, finds a changed dataset or
summary entry, and its cases are valid scenarios."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import h5py
import numpy as np

from tethernet.model.scenario import load_scenario

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "result_hashes.py"


def _tool():
    spec = importlib.util.spec_from_file_location("result_hashes", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _results(path: Path, position: np.ndarray) -> Path:
    with h5py.File(path, "w") as f:
        f.create_dataset("samples/node_position", data=position)
        f.create_dataset("net/nodes_per_side", data=6)
    return path


def test_compare_finds_a_changed_dataset_and_summary(tmp_path, capsys):
    tool = _tool()
    position = np.arange(12.0).reshape(2, 2, 3)
    moved = position.copy()
    moved[1, 1, 2] = np.nextafter(moved[1, 1, 2], np.inf)  # one bit
    same = tool.dataset_hashes(_results(tmp_path / "a.h5", position))
    assert same == tool.dataset_hashes(_results(tmp_path / "b.h5", position.copy()))
    assert set(same) == {"samples/node_position", "net/nodes_per_side"}
    other = tool.dataset_hashes(_results(tmp_path / "c.h5", moved))
    summary = {"steps_accepted": 10, "steps_rejected": 2, "events": {"closure": 4.8}}

    def write(name, datasets, summary):
        path = tmp_path / name
        path.write_text(json.dumps({"capture": {"summary": summary, "datasets": datasets}}))
        return path

    before = write("before.json", same, summary)
    assert tool.compare(before, write("same.json", same, dict(summary))) == 0
    assert "all the same" in capsys.readouterr().out
    assert tool.compare(before, write("moved.json", other, summary)) == 1
    assert "datasets: samples/node_position" in capsys.readouterr().out
    assert tool.compare(before, write("steps.json", same, {**summary, "steps_rejected": 3})) == 1
    assert "summary: steps_rejected" in capsys.readouterr().out


def test_its_cases_are_scenarios():
    for scenario, overrides in _tool().CASES.values():
        load_scenario(scenario, overrides)

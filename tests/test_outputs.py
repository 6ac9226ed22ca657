"""The output catalogue (model/outputs.py) against the compiled stepper's sample buffer and
the results file written from it. Nothing here compiles a kernel."""

from __future__ import annotations

import h5py
import numpy as np

from tethernet.model.outputs import (CONTACT_EVENT_FIELDS, ENERGY_TERMS, EVENTS,
                                     SAMPLE_FIELDS)
from tethernet.model.scenario import load_scenario
from tethernet.results import EVENT_DTYPE, ResultsWriter, load


def test_samples_tuple_matches_the_catalogue():
    """The stepper's ``Samples`` buffer has one array per catalogued sample field, in the
    catalogue's order (``count``, the rows filled, is the buffer's own)."""
    from tethernet.kernels.steppers.common import Samples

    assert Samples._fields[0] == "count"
    assert list(Samples._fields[1:]) == list(SAMPLE_FIELDS)


def test_catalogue_entries_are_complete():
    for name, f in SAMPLE_FIELDS.items():
        assert f.unit and f.description, name
        assert f.shape[0] == "K", name
        assert all(d in ("N", "P", "D", "L", "S") or isinstance(d, int)
                   for d in f.shape[1:]), name
        np.dtype(f.dtype)
    assert len(ENERGY_TERMS) == 7 and {t.unit for t in ENERGY_TERMS.values()} == {"J"}
    assert SAMPLE_FIELDS["energy"].shape == ("K", 7)
    assert list(EVENTS) == ["first_contact", "closure", "reopen", "closing_started",
                            "mouth_closed", "closing_locked"]
    assert list(EVENT_DTYPE.names) == list(CONTACT_EVENT_FIELDS)


def test_results_file_carries_the_catalogue(tmp_path):
    """The writer labels every dataset with the catalogue's unit and description, and the
    reader's events are the catalogue's."""
    scenario = load_scenario("capture")
    nodes, threads = 3, 2
    sizes = {"N": nodes, "P": threads, "D": len(scenario.debris), "L": 1, "S": 4}
    shapes = {name: (tuple(sizes.get(d, d) for d in f.shape[1:]), np.dtype(f.dtype))
              for name, f in SAMPLE_FIELDS.items()}
    net = {"node_mass": (np.ones(nodes), "kg")}
    writer = ResultsWriter(tmp_path / "results.h5", scenario, net, shapes, 4)
    writer.append_samples({name: np.zeros((1, *shape), dtype)
                           for name, (shape, dtype) in shapes.items()}, 1)
    writer.close()
    with h5py.File(tmp_path / "results.h5") as f:
        assert set(f["samples"]) == set(SAMPLE_FIELDS)
        for name, ds in f["samples"].items():
            assert ds.attrs["units"] == SAMPLE_FIELDS[name].unit
            assert ds.attrs["description"] == SAMPLE_FIELDS[name].description
        assert "peak_normal_force: " in f["contact_events"].attrs["description"]
    assert set(load(tmp_path / "results.h5").events) == set(EVENTS)

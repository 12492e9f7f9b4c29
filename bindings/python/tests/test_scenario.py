"""A smoke run of the paper's scenario: the documented keys, finite values,
consistent series."""

import numpy as np

import hitl_formation as hf


def test_paper_scenario_smoke():
    series, table = hf.run_paper("modified", True, duration=2.0, first_end=1.0, every=10)
    assert tuple(table) == hf.TABLE_KEYS
    assert all(np.isfinite(v) for v in table.values())
    assert table["faults"] == 0
    assert 0.0 < table["first_rms"] <= table["first_peak"]
    assert 0.0 <= table["rate_limited_fraction"] <= 1.0
    k = 201  # ticks 0..2000 at 1 kHz, every 10th
    assert series["t"].shape == (k,)
    assert np.allclose(np.diff(series["t"]), 0.01)
    assert series["followers"].shape == (k, 2, 3) and series["force"].shape == (k, 3)
    assert np.max(np.abs(series["error"] - (series["followers"] - series["desired"]))) < 1e-15
    for v in series.values():
        assert np.all(np.isfinite(v))


def test_feedback_lowers_the_first_window_error():
    """The paper's claim on a short run (the README table's first column)."""
    runs = [hf.run_paper("modified", fb, duration=3.0, first_end=2.0, every=1000)[1] for fb in (False, True)]
    assert runs[1]["first_rms"] < runs[0]["first_rms"]

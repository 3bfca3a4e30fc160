"""Background noise: standard normal within the table's resolution, seeded, resumable."""

from __future__ import annotations

from statistics import NormalDist

import numpy as np
import pytest

from flocke.neural.noise import fill_standard_normal, normal_table, seeded_state


def test_samples_are_standard_normal():
    out = np.zeros(400_000, dtype=np.float32)
    fill_standard_normal(seeded_state(np.random.default_rng(1)), normal_table(), out)
    assert out.mean() == pytest.approx(0.0, abs=0.01)
    assert out.std() == pytest.approx(1.0, abs=0.01)
    for q in (0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99):
        assert np.quantile(out, q) == pytest.approx(NormalDist().inv_cdf(q), abs=0.02)
    assert np.abs(out).max() < 3.8  # bounded tails
    assert abs(np.corrcoef(out[:-1], out[1:])[0, 1]) < 0.01  # no serial correlation


def test_same_seed_same_stream_and_the_state_resumes_it():
    table = normal_table()
    a, b = seeded_state(np.random.default_rng(5)), seeded_state(np.random.default_rng(5))
    x, y = np.zeros(1000, np.float32), np.zeros(1000, np.float32)
    fill_standard_normal(a, table, x)
    saved = a.copy()
    fill_standard_normal(a, table, x)
    fill_standard_normal(b, table, y)
    fill_standard_normal(b, table, y)
    np.testing.assert_array_equal(x, y)
    z = np.zeros(1000, np.float32)
    fill_standard_normal(saved, table, z)
    np.testing.assert_array_equal(z, x)
    c = seeded_state(np.random.default_rng(6))
    fill_standard_normal(c, table, z)
    assert not np.array_equal(z, x)

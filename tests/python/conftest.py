"""Shared helpers of the Python tests: random small models from numpy and a brute-force reference."""

import itertools
import os

import numpy as np
import pytest

import gmopt

SHARED = os.environ.get("GMOPT_SHARED_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))


def random_edges(rng, n, shape):
    if shape == "chain":
        return [(u, u + 1) for u in range(n - 1)]
    if shape == "cycle" and n >= 3:
        return [(u, (u + 1) % n) for u in range(n)]
    if shape == "complete":
        return [(u, v) for u in range(n) for v in range(u + 1, n)]
    pairs = [(u, v) for u in range(n) for v in range(u + 1, n)]
    keep = [p for p in pairs if rng.random() < 0.5] or pairs[:1]
    return keep


def random_model(rng, n, labels, kind, hard=0.0, flip=True):
    """A model of `kind` ('table', 'potts', 'truncated_linear') on a random graph; unaries in [0, 2) for the metric
    kinds (so that expansion's factor-2 bound applies), in [-2, 2) for tables; a share `hard` of +inf entries."""
    shape = ["chain", "cycle", "complete", "random"][rng.integers(4)]
    edges = np.array(random_edges(rng, n, shape), dtype=np.int64)
    if flip and len(edges):
        swap = rng.random(len(edges)) < 0.5
        edges[swap] = edges[swap][:, ::-1]
    low = 0.0 if kind != "table" else -2.0
    unaries = rng.uniform(low, 2.0, size=(n, labels))
    if hard > 0:
        unaries[rng.random(unaries.shape) < hard] = np.inf
    if kind == "table":
        tables = rng.uniform(-2.0, 2.0, size=(len(edges), labels, labels))
        if hard > 0:
            tables[rng.random(tables.shape) < hard] = np.inf
        return gmopt.Model(unaries, edges, pairwise=tables)
    weights = rng.uniform(0.0, 2.0, size=len(edges))
    if kind == "potts":
        return gmopt.Model(unaries, edges, potts=weights)
    return gmopt.Model(unaries, edges, truncated_linear=weights, truncation=2.0)


def all_energies(model):
    """Every labelling and its energy, by enumeration through Model.energy (exact sums)."""
    ranges = [range(k) for k in model.num_labels]
    labelings = [np.array(x) for x in itertools.product(*ranges)]
    return labelings, np.array([model.energy(x) for x in labelings])


@pytest.fixture
def rng():
    return np.random.default_rng(12345)

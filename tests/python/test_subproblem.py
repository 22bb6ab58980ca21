"""The subproblem driver from Python: the theorem's example, both ways of giving the costs, and partial
optimality checked by brute force."""

import itertools

import numpy as np
import pytest

import gmopt


def line_model():
    """Fourteen points on a line in three rigid groups (the object 0..5 and two look-alikes), as in
    examples/subproblem_theorem.cpp: QPBO on the whole model labels nothing."""
    scene = np.array([0, 0.3, 0.6, 0.9, 1.2, 1.5, 5, 5.3, 5.6, 5.9, 10, 10.3, 10.6, 10.9])
    coord = np.array([0, 0.3, 0.6, 0.9, 1.2, 1.5, 0.1, 0.4, 0.7, 1.0, 0.5, 0.8, 1.1, 1.4])
    n, diameter = len(scene), 2.0
    unaries = np.tile([0.0, -0.5], (n, 1))

    def pairwise(u, v):
        d = abs(scene[u] - scene[v])
        t11 = np.inf if d > diameter else 2.0 * abs(abs(coord[u] - coord[v]) - d)
        return np.array([[0.0, 0.0], [0.0, t11]])

    return unaries, pairwise, [[0, 1, 2], [3, 4, 5], [6, 7, 8, 9], [10, 11, 12, 13]]


def test_the_candidate_holding_the_object_labels_it():
    unaries, pairwise, components = line_model()
    results = gmopt.solve_candidate_submodels(unaries, pairwise, components)
    assert results[0].labeled_ones == 6 and list(results[0].nodes[:3]) == [0, 1, 2]
    assert list(results[0].partial[:6]) == [1] * 6 and (results[0].partial[6:] == 0).all()
    n = len(unaries)
    dense = np.zeros((n, n, 2, 2))
    for u in range(n):
        for v in range(u + 1, n):
            dense[u, v] = pairwise(u, v)
    again = gmopt.solve_candidate_submodels(unaries, dense, components)
    assert [list(r.partial) for r in again] == [list(r.partial) for r in results]
    paper = gmopt.solve_candidate_submodels(unaries, dense, components, rule="paper")
    assert len(paper) == len(results)


def energy(unaries, dense, x):
    n = len(x)
    return sum(unaries[u, x[u]] for u in range(n)) + sum(
        dense[u, v, x[u], x[v]] for u in range(n) for v in range(u + 1, n))


def test_a_candidate_containing_an_optimums_inliers_is_partially_optimal():
    rng = np.random.default_rng(21)
    for _ in range(30):
        n = int(rng.integers(4, 9))
        pos = rng.uniform(0, 3, size=n)
        unaries = np.column_stack([np.zeros(n), rng.uniform(-1, 0, size=n)])
        dense = np.zeros((n, n, 2, 2))
        for u in range(n):
            for v in range(u + 1, n):
                dense[u, v, 1, 1] = np.inf if abs(pos[u] - pos[v]) > 1.0 else rng.uniform(-0.2, 0.5)
        order = rng.permutation(n)
        components = [list(map(int, order[i:i + 2])) for i in range(0, n, 2)]
        labelings = list(itertools.product([0, 1], repeat=n))
        energies = [energy(unaries, dense, x) for x in labelings]
        best = min(energies)
        optima = [np.array(x) for x, e in zip(labelings, energies) if e <= best + 1e-9]
        results = gmopt.solve_candidate_submodels(unaries, dense, components, min_component=1)
        for r in results:
            holds = [x for x in optima if set(np.flatnonzero(x)) <= set(r.nodes)]
            if holds:  # Proposition 1 with the corollary: the lifted persistencies agree with an optimum
                fixed = r.partial >= 0
                assert any(np.array_equal(x[fixed], r.partial[fixed]) for x in optima)
        # The guaranteed rule: some candidate contains the inliers of an optimum (or the optimum has none).
        assert any(set(np.flatnonzero(x)) <= set(r.nodes) for x in optima for r in results) or any(
            not x.any() for x in optima)


def test_bad_inputs_raise():
    unaries, pairwise, components = line_model()
    with pytest.raises(ValueError, match="more than one component"):
        gmopt.solve_candidate_submodels(unaries, pairwise, [[0, 1], [1, 2]])
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        gmopt.solve_candidate_submodels(np.zeros((3, 3)), pairwise, components)
    with pytest.raises(ValueError, match="rule"):
        gmopt.solve_candidate_submodels(unaries, pairwise, components, rule="greedy")
    with pytest.raises(ValueError, match="2 x 2"):
        gmopt.solve_candidate_submodels(unaries, lambda u, v: [0.0], components)
    with pytest.raises(ValueError, match="infinite cost outside"):
        gmopt.solve_candidate_submodels(unaries, lambda u, v: [[np.inf, 0], [0, 0]], components)

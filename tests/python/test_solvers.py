"""Every solver against exhaustive search on random small models from numpy, and exhaustive search against a
brute force in Python."""

import numpy as np
import pytest

import gmopt
from conftest import all_energies, random_model

TOL = 1e-9


def check_result(model, r, optimum):
    assert r.energy == model.energy(r.labeling)
    assert r.time_s >= r.setup_s >= 0
    if not np.isfinite(optimum):  # infeasible: every labelling is +inf
        assert np.isinf(r.energy) and r.status in ("infeasible", "no_finite_labeling")
        return
    assert np.isfinite(r.energy), r.solver + " found no finite labelling although one exists"
    tol = TOL * max(1.0, abs(optimum))
    assert r.energy >= optimum - tol
    if r.has_lower_bound:
        assert r.lower_bound <= optimum + tol
    if r.status == "optimal":
        assert r.energy <= optimum + tol
    assert r.status not in ("infeasible", "no_finite_labeling")


@pytest.mark.parametrize("kind", ["table", "potts", "truncated_linear"])
def test_exhaustive_search_is_the_brute_force_optimum(rng, kind):
    for _ in range(40):
        m = random_model(rng, int(rng.integers(2, 6)), int(rng.integers(2, 4)), kind, hard=0.1)
        labelings, energies = all_energies(m)
        r = gmopt.exhaustive_search(m)
        assert r.energy == energies.min()
        assert r.energy == m.energy(r.labeling)
        assert r.status == ("optimal" if np.isfinite(energies.min()) else "infeasible")


@pytest.mark.parametrize("kind", ["table", "potts", "truncated_linear"])
def test_every_solver_against_the_exact_optimum(rng, kind):
    solvers = {
        "trws": lambda m: gmopt.trws(m, max_iterations=30),
        "trws-float": lambda m: gmopt.trws(m, max_iterations=30, messages="float"),
        "icm": gmopt.icm,
        "fusion": lambda m: gmopt.fusion_moves(m, trws_iterations=5),
    }
    for trial in range(150):
        labels = int(rng.integers(2, 4))
        m = random_model(rng, int(rng.integers(3, 7)), labels, kind, hard=0.15 if trial % 3 == 0 else 0.0)
        optimum = gmopt.exhaustive_search(m).energy
        for name, solve in solvers.items():
            check_result(m, solve(m), optimum)
        if kind != "table" and trial % 3 != 0:  # metric: expansion within 2x (Potts), swap a local optimum
            e = gmopt.alpha_expansion(m)
            check_result(m, e, optimum)
            if kind == "potts":
                assert e.energy <= 2 * optimum + TOL
            check_result(m, gmopt.alpha_beta_swap(m), optimum)
        if labels == 2:
            for r in (gmopt.qpbo(m), gmopt.qpbo(m, improve_rounds=3), gmopt.qpbo(m, probe=True)):
                check_result(m, r, optimum)
                check_persistency(m, r)


def check_persistency(model, r):
    """QPBO's labelled nodes agree with some optimum."""
    if r.precision_limited:
        return
    labelings, energies = all_energies(model)
    best = energies.min()
    if not np.isfinite(best):
        return
    fixed = r.partial >= 0
    optima = [x for x, e in zip(labelings, energies) if e <= best + 1e-9 * max(1, abs(best))]
    assert any(np.array_equal(x[fixed], r.partial[fixed]) for x in optima)


def test_qpbo_partial_marks_unlabelled_nodes_with_minus_one(rng):
    # A frustrated binary cycle: the roof dual labels nothing.
    u = np.zeros((3, 2))
    m = gmopt.Model(u, [[0, 1], [1, 2], [0, 2]], pairwise=np.array([[[1, 0], [0, 1]]] * 3, dtype=float))
    r = gmopt.qpbo(m)
    assert r.partial.dtype == np.int8
    assert list(r.partial) == [-1, -1, -1] and r.labeled == 0
    assert gmopt.trws(m).labeling.shape == (3,)


def test_expansion_and_swap_reject_terms_that_are_not_metric():
    u = np.zeros((3, 3))
    t = np.zeros((2, 3, 3))
    t[:, 0, 2] = t[:, 2, 0] = 5.0  # d(0,2) > d(0,1) + d(1,2): not a metric
    t[:, 0, 1] = t[:, 1, 0] = t[:, 1, 2] = t[:, 2, 1] = 1.0
    m = gmopt.Model(u, [[0, 1], [1, 2]], pairwise=t)
    # Expanding label 1 where edge (0, 1) holds (0, 2) meets theta(0,2) > theta(0,1) + theta(1,2).
    with pytest.raises(ValueError, match="not a metric"):
        gmopt.alpha_expansion(m, initial=[0, 2, 0], label_order=[1])
    assert np.isfinite(gmopt.fusion_moves(m).energy)


def test_progress_callbacks_see_each_iteration_and_can_stop():
    rng = np.random.default_rng(3)
    m = random_model(rng, 30, 4, "table")
    seen = []
    r = gmopt.trws(m, max_iterations=50, bound_tolerance=-1, progress=lambda d: seen.append(d) or len(seen) < 3)
    assert [d["iteration"] for d in seen] == [1, 2, 3]
    assert r.status == "stopped_by_callback" and r.iterations == 3
    assert len(r.history) == r.iterations
    cycles = []
    gmopt.alpha_expansion(random_model(rng, 10, 3, "potts"), progress=lambda d: cycles.append(d["cycle"]))
    assert cycles and cycles[0] == 1


def test_an_exception_in_a_callback_reaches_the_caller():
    m = random_model(np.random.default_rng(4), 8, 3, "table")

    def fail(_):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        gmopt.trws(m, progress=fail)


def test_fusion_takes_a_users_proposals():
    rng = np.random.default_rng(5)
    m = random_model(rng, 6, 3, "table")
    best = gmopt.exhaustive_search(m)
    calls = []

    def propose(round_, x):
        calls.append(round_)
        return best.labeling if len(calls) == 1 else None

    r = gmopt.fusion_moves(m, alpha_proposals=False, propose=propose)
    assert r.energy == best.energy
    assert calls[0] == 1  # rounds count from 1


def test_solver_arguments_are_checked():
    m = gmopt.Model(np.zeros((3, 2)), [[0, 1]], potts=1.0)
    with pytest.raises(ValueError, match="messages"):
        gmopt.trws(m, messages="half")
    with pytest.raises(ValueError, match="initial"):
        gmopt.icm(m, initial=[0, 2, 0])
    with pytest.raises(ValueError, match="initial"):
        gmopt.icm(m, initial=[0, 1])
    with pytest.raises(ValueError, match="order"):
        gmopt.trws(m, order=[0, 0, 1])
    with pytest.raises(TypeError):
        gmopt.trws(m, 10)  # keyword arguments only
    with pytest.raises(ValueError, match="binary|two labels|2 labels"):
        gmopt.qpbo(gmopt.Model(np.zeros((2, 3)), [[0, 1]], potts=1.0))


def test_the_gil_is_released_while_a_solver_runs():
    import threading

    rng = np.random.default_rng(8)
    m = gmopt.grid_model(rng.uniform(0, 1, size=(150, 150, 8)), potts=0.3)
    done = []
    t = threading.Thread(target=lambda: done.append(gmopt.trws(m, max_iterations=30, bound_tolerance=-1)))
    spins = 0
    t.start()
    while t.is_alive():  # runs only while the solver thread does not hold the GIL
        spins += 1
    t.join()
    assert done and done[0].iterations == 30
    assert spins > 10000

"""Models from numpy: what is viewed and what is copied, every kind of term, and bad inputs."""

import numpy as np
import pytest

import gmopt


def brute_energy(unaries, edges, table, x, constant=0.0):
    return constant + sum(unaries[u][x[u]] for u in range(len(x))) + sum(
        table(e, x[u], x[v]) for e, (u, v) in enumerate(edges))


def test_c_contiguous_float64_unaries_are_used_in_place():
    u = np.random.default_rng(1).uniform(size=(50, 4))
    m = gmopt.Model(u, gmopt.grid_edges(5, 10), potts=0.5)
    assert np.shares_memory(m.unaries, u)
    assert not m.unaries.flags.writeable
    t = np.random.default_rng(2).uniform(size=(m.num_edges, 4, 4))
    mt = gmopt.Model(u, gmopt.grid_edges(5, 10), pairwise=t)
    assert np.shares_memory(mt.unaries, u)
    # Other layouts are converted once: float32, Fortran order, a strided view.
    for other in (u.astype(np.float32), np.asfortranarray(u), np.repeat(u, 2, axis=1)[:, ::2]):
        c = gmopt.Model(other, gmopt.grid_edges(5, 10), potts=0.5)
        assert not np.shares_memory(c.unaries, other)
        np.testing.assert_allclose(c.unaries, other, rtol=1e-6)


def test_the_model_keeps_its_arrays_alive():
    m = gmopt.Model(np.arange(6, dtype=float).reshape(3, 2), np.array([[0, 1], [1, 2]]), pairwise=np.zeros((2, 2, 2)))
    import gc

    gc.collect()
    assert m.energy([1, 1, 1]) == 1 + 3 + 5
    assert gmopt.trws(m).energy == 0 + 2 + 4


@pytest.mark.parametrize("kind", ["pairwise", "potts", "truncated_linear", "truncated_quadratic"])
def test_energies_follow_the_definition_with_edges_in_either_order(kind):
    rng = np.random.default_rng(7)
    n, L = 5, 4
    u = rng.uniform(-1, 1, size=(n, L))
    edges = np.array([[0, 1], [2, 1], [3, 0], [4, 2], [1, 4]])
    w = rng.uniform(0, 2, size=len(edges))
    t = rng.uniform(-1, 1, size=(len(edges), L, L))
    terms = {
        "pairwise": (dict(pairwise=t), lambda e, a, b: t[e, a, b]),
        "potts": (dict(potts=w), lambda e, a, b: w[e] * (a != b)),
        "truncated_linear": (dict(truncated_linear=w, truncation=2.0), lambda e, a, b: w[e] * min(abs(a - b), 2.0)),
        "truncated_quadratic": (dict(truncated_quadratic=w, truncation=5.0),
                                lambda e, a, b: w[e] * min((a - b) ** 2, 5.0)),
    }
    kw, f = terms[kind]
    m = gmopt.Model(u, edges, constant=0.25, **kw)
    assert m.kind == ("table" if kind == "pairwise" else kind)
    assert (m.edges[:, 0] < m.edges[:, 1]).all()
    for _ in range(30):
        x = rng.integers(0, L, size=n)
        assert m.energy(x) == pytest.approx(brute_energy(u, edges, f, x, 0.25), abs=1e-12)


def test_label_counts_that_differ_per_node():
    unaries = [np.array([0.0, 1.0]), np.array([0.5, 0.0, 2.0]), np.array([1.0])]
    tables = [np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 1.0]]), np.array([[3.0], [0.0], [1.0]])]
    m = gmopt.Model(unaries, [[0, 1], [1, 2]], pairwise=tables)
    assert list(m.num_labels) == [2, 3, 1] and m.max_labels == 3
    assert isinstance(m.unaries, list)
    r = gmopt.exhaustive_search(m)
    assert r.energy == m.energy(r.labeling) == pytest.approx(min(
        unaries[0][a] + unaries[1][b] + unaries[2][0] + tables[0][a][b] + tables[1][b][0]
        for a in range(2) for b in range(3)))
    p = gmopt.Model(unaries, [[1, 0]], potts=2.0)
    assert p.energy([1, 0, 0]) == 1.0 + 0.5 + 1.0 + 2.0


def test_grid_model_numbers_pixels_in_raster_order():
    h, w, L = 3, 4, 2
    u = np.zeros((h, w, L))
    m4 = gmopt.grid_model(u, 4, potts=1.0)
    m8 = gmopt.grid_model(u, 8, potts=1.0)
    assert m4.num_nodes == h * w and m4.num_edges == h * (w - 1) + (h - 1) * w
    assert m8.num_edges == m4.num_edges + 2 * (h - 1) * (w - 1)
    assert [0, 1] in m4.edges.tolist() and [0, 4] in m4.edges.tolist()
    assert np.shares_memory(m4.unaries, u)


def test_hard_constraints_as_infinity():
    u = np.array([[0.0, np.inf], [np.inf, 0.0]])
    t = np.array([[[0.0, np.inf], [0.0, 0.0]]])
    m = gmopt.Model(u, [[0, 1]], pairwise=t)
    assert gmopt.exhaustive_search(m).status == "infeasible"
    assert gmopt.trws(m).status in ("infeasible", "no_finite_labeling")


@pytest.mark.parametrize("bad, message", [
    (dict(unaries=np.zeros(3), edges=np.zeros((0, 2), int)), "shape"),
    (dict(unaries=np.array([[0.0, np.nan]]), edges=np.zeros((0, 2), int)), "NaN"),
    (dict(unaries=np.array([[0.0, -np.inf]]), edges=np.zeros((0, 2), int)), "-inf"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 2]], potts=1.0), "outside"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 0]], potts=1.0), "self-loop"),
    (dict(unaries=np.zeros((3, 2)), edges=[[0, 1], [1, 0]], potts=1.0), "both join"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1, 1]], potts=1.0), r"\(E, 2\)"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], potts=[1.0, 2.0]), "potts"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], truncated_linear=-1.0), "weight"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], truncated_linear=np.nan), "weight"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], pairwise=np.zeros((1, 3, 3))), "shape"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], pairwise=np.full((1, 2, 2), np.nan)), "NaN"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]]), "pairwise terms"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], potts=1.0, truncated_linear=1.0), "one of"),
    (dict(unaries=np.zeros((2, 2)), edges=[[0, 1]], potts=1.0, truncation=2.0), "truncation"),
    (dict(unaries=[np.zeros(2), np.zeros(3)], edges=[[0, 1]], pairwise=[np.zeros((3, 2))]), "shape"),
    (dict(unaries=[np.zeros(2), np.zeros(3)], edges=[[0, 1]], truncated_linear=-1.0), "weight"),
])
def test_bad_models_raise_value_errors_that_say_what_is_wrong(bad, message):
    with pytest.raises(ValueError, match=message):
        gmopt.Model(**bad)


@pytest.mark.parametrize("bad", [
    dict(unaries=np.array([["a", "b"]]), edges=np.zeros((0, 2), int)),
    dict(unaries="costs", edges=np.zeros((0, 2), int)),
    dict(unaries=np.zeros((2, 2)), edges=np.array([[0.0, 1.0]]), potts=1.0),
    dict(unaries=np.zeros((2, 2), dtype=complex), edges=np.zeros((0, 2), int)),
])
def test_wrong_types_raise_type_errors(bad):
    with pytest.raises(TypeError):
        gmopt.Model(**bad)


def test_labelings_are_checked():
    m = gmopt.Model(np.zeros((2, 3)), [[0, 1]], potts=1.0)
    with pytest.raises(ValueError, match="outside"):
        m.energy([0, 3])
    with pytest.raises(ValueError, match="expected 2 labels"):
        m.energy([0])
    with pytest.raises(TypeError):
        m.energy([0.5, 1.0])

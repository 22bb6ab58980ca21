"""gmopt: energy minimisation on discrete pairwise graphical models, from numpy.

    import numpy as np, gmopt
    m = gmopt.Model(unaries, edges, potts=0.5)       # unaries (N, L), edges (E, 2)
    r = gmopt.trws(m, max_iterations=50)
    r.labeling, r.energy, r.lower_bound, r.status

See docs/python.md for the whole interface and a worked example.
"""

import numpy as _np

from ._gmopt import (  # noqa: F401
    Model,
    Result,
    Subproblem,
    __version__,
    alpha_beta_swap,
    alpha_expansion,
    exhaustive_search,
    fusion_moves,
    grid_edges,
    icm,
    qpbo,
    read_uai,
    solve_candidate_submodels,
    trws,
    write_uai,
)


def grid_model(unaries, connectivity=4, **terms):
    """A model on a height x width pixel grid.

    unaries: (H, W, L) array; node y * W + x is pixel (x, y) (a C-contiguous float64 array is used in place).
    connectivity: 4 or 8. terms: as for Model (potts=, truncated_linear=, truncation=, pairwise=, constant=);
    per-edge values follow grid_edges(H, W, connectivity).
    """
    u = _np.asarray(unaries)
    if u.ndim != 3:
        raise ValueError("unaries: expected shape (H, W, L), got %r" % (u.shape,))
    h, w, labels = u.shape
    return Model(u.reshape(h * w, labels), grid_edges(h, w, connectivity), **terms)


__all__ = [
    "Model",
    "Result",
    "Subproblem",
    "alpha_beta_swap",
    "alpha_expansion",
    "exhaustive_search",
    "fusion_moves",
    "grid_edges",
    "grid_model",
    "icm",
    "qpbo",
    "read_uai",
    "solve_candidate_submodels",
    "trws",
    "write_uai",
]

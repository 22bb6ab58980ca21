# Type stubs of the gmopt Python module (gmopt._gmopt and grid_model).
from typing import Callable, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Progress = Callable[[Dict[str, float]], Optional[bool]]

class Model:
    def __init__(
        self,
        unaries: Union[ArrayLike, Sequence[ArrayLike]],
        edges: ArrayLike,
        *,
        pairwise: Optional[Union[ArrayLike, Sequence[ArrayLike]]] = ...,
        potts: Optional[ArrayLike] = ...,
        truncated_linear: Optional[ArrayLike] = ...,
        truncated_quadratic: Optional[ArrayLike] = ...,
        truncation: Optional[ArrayLike] = ...,
        constant: float = ...,
    ) -> None: ...
    @property
    def num_nodes(self) -> int: ...
    @property
    def num_edges(self) -> int: ...
    @property
    def max_labels(self) -> int: ...
    @property
    def num_labels(self) -> npt.NDArray[np.int32]: ...
    @property
    def constant(self) -> float: ...
    @property
    def kind(self) -> str: ...
    @property
    def edges(self) -> npt.NDArray[np.int64]: ...
    @property
    def unaries(self) -> Union[npt.NDArray[np.float64], List[npt.NDArray[np.float64]]]: ...
    def energy(self, labeling: ArrayLike) -> float: ...

class Result:
    solver: str
    energy: float
    lower_bound: float
    has_lower_bound: bool
    bound_margin: float
    precision_limited: bool
    repaired: bool
    iterations: int
    status: str
    time_s: float
    setup_s: float
    labeled: int
    moves: int
    history: List[Dict[str, float]]
    @property
    def labeling(self) -> npt.NDArray[np.int32]: ...
    @property
    def solve_s(self) -> float: ...
    @property
    def partial(self) -> Optional[npt.NDArray[np.int8]]: ...

class Subproblem:
    candidate: int
    nodes: List[int]
    components: List[int]
    submodel_nodes: int
    labeled: int
    labeled_ones: int
    lower_bound: float
    time_s: float
    @property
    def partial(self) -> npt.NDArray[np.int8]: ...
    @property
    def labeling(self) -> npt.NDArray[np.int32]: ...

def grid_edges(height: int, width: int, connectivity: int = ...) -> npt.NDArray[np.int64]: ...
def grid_model(unaries: ArrayLike, connectivity: int = ..., **terms: object) -> Model: ...
def read_uai(path: str, domain: str = ..., detect_potts: bool = ...) -> Model: ...
def write_uai(model: Model, path: str, domain: str = ...) -> None: ...
def trws(
    model: Model,
    *,
    max_iterations: int = ...,
    bound_tolerance: float = ...,
    optimality_tolerance: float = ...,
    time_limit: Optional[float] = ...,
    order: Optional[ArrayLike] = ...,
    extract_every: int = ...,
    messages: str = ...,
    progress: Optional[Progress] = ...,
    keep_history: bool = ...,
) -> Result: ...
def qpbo(
    model: Model,
    *,
    persistency: str = ...,
    probe: bool = ...,
    probe_time_limit: float = ...,
    improve_rounds: int = ...,
    seed: int = ...,
    time_limit: Optional[float] = ...,
) -> Result: ...
def alpha_expansion(
    model: Model,
    *,
    max_cycles: int = ...,
    time_limit: Optional[float] = ...,
    label_order: Optional[Sequence[int]] = ...,
    initial: Optional[ArrayLike] = ...,
    adaptive_cycles: bool = ...,
    progress: Optional[Progress] = ...,
) -> Result: ...
def alpha_beta_swap(
    model: Model,
    *,
    max_cycles: int = ...,
    time_limit: Optional[float] = ...,
    label_order: Optional[Sequence[int]] = ...,
    initial: Optional[ArrayLike] = ...,
    progress: Optional[Progress] = ...,
) -> Result: ...
def fusion_moves(
    model: Model,
    *,
    max_rounds: int = ...,
    time_limit: Optional[float] = ...,
    alpha_proposals: bool = ...,
    random_proposals: int = ...,
    trws_iterations: int = ...,
    seed: int = ...,
    improve_rounds: int = ...,
    probe: bool = ...,
    initial: Optional[ArrayLike] = ...,
    propose: Optional[Callable[[int, npt.NDArray[np.int32]], Optional[ArrayLike]]] = ...,
    progress: Optional[Progress] = ...,
) -> Result: ...
def icm(
    model: Model, *, max_iterations: int = ..., time_limit: Optional[float] = ..., initial: Optional[ArrayLike] = ...
) -> Result: ...
def exhaustive_search(model: Model, *, max_states: int = ...) -> Result: ...
def solve_candidate_submodels(
    unaries: ArrayLike,
    pairwise: Union[ArrayLike, Callable[[int, int], ArrayLike]],
    components: Sequence[Sequence[int]],
    *,
    rule: str = ...,
    min_component: int = ...,
    improve_rounds: int = ...,
) -> List[Subproblem]: ...

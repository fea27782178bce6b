"""The models: `crane.models()`, `crane.model(key)` and the `Model` object."""

from __future__ import annotations

from typing import Any, Dict, List, NamedTuple, Optional, Tuple, Union

import numpy as np

from . import _crane
from ._arrays import _numbers, from_pair, vector_or_batch
from ._crane import InputError


class Parameter(NamedTuple):
    """A model parameter as the model file declares it."""

    name: str
    """Name in the model file, e.g. ``"M"``."""
    default: float
    """Default value (always admissible)."""
    unit: str
    """Unit, e.g. ``"kg"``."""
    admissible: str
    """The admissible set as the command line names it: ``"positive"``, ``"nonnegative"``,
    ``"finite"`` or ``"in [lo, hi]"``."""
    bounds: Tuple[float, float]
    """The closure of the admissible set, ``(lo, hi)`` (``positive`` is ``(0, inf)``, open at 0)."""
    doc: str
    """One-line description."""


class Input(NamedTuple):
    """A model input."""

    name: str
    unit: str
    doc: str
    drives: Optional[str]
    """The coordinate the input drives."""
    limits: Optional[Tuple[float, float]]
    """Actuator limits the model file declares, if any."""


class Coordinate(NamedTuple):
    """A generalized coordinate."""

    name: str
    velocity: str
    unit: str
    doc: str
    range: Tuple[float, float]


class Model:
    """One crane model of ``model/``, by its command-line key.

    ``Model("tower")`` and ``crane.model("tower")`` are the same; every function of the
    package that takes a model takes a key or a ``Model``.
    """

    def __init__(self, key: Union[str, "Model"]):
        key = key.key if isinstance(key, Model) else key
        if not isinstance(key, str):
            raise InputError(f"a model is a key such as \"tower\" or a crane.Model, got {key!r}.")
        info = _crane._info(key)
        self.key: str = info["key"]
        """The command-line key (``--model tower``)."""
        self.name: str = info["name"]
        self.doc: str = info["doc"]
        self.file: str = info["file"]
        """The model file, relative to the repository."""
        self.study: Optional[str] = info["study"]
        """The model's own study file, if it has one (else the default study)."""
        nq, nx, nu, ny = info["dims"]
        self.nq, self.nx, self.nu, self.ny = int(nq), int(nx), int(nu), int(ny)
        self.states: List[str] = list(info["states"])
        """State names, interleaved ``[q1, q1', q2, q2', ...]``."""
        self.outputs: List[str] = list(info["outputs"])
        """The measured states (``y = C x`` selects them)."""
        self.output_indices: List[int] = list(info["output_indices"])
        self.points: List[str] = list(info["points"])
        """The crane's named points (``eval(...)["points"]`` by name)."""
        self.coordinates: List[Coordinate] = [
            Coordinate(c["name"], c["velocity"], c["unit"], c["doc"], tuple(c["range"]))
            for c in info["coordinates"]
        ]
        self.inputs: List[Input] = [
            Input(
                u["name"], u["unit"], u["doc"], u["drives"],
                None if u["limits"] is None else tuple(u["limits"]),
            )
            for u in info["inputs"]
        ]
        self.parameters: List[Parameter] = [
            Parameter(
                p["name"], p["default"], p["unit"], p["admissible"], tuple(p["bounds"]), p["doc"]
            )
            for p in info["parameters"]
        ]

    def __repr__(self) -> str:
        return f"crane.Model({self.key!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Model) and other.key == self.key

    def __hash__(self) -> int:
        return hash(self.key)

    def __reduce__(self):
        return (Model, (self.key,))

    @property
    def input_names(self) -> List[str]:
        return [u.name for u in self.inputs]

    @property
    def C(self) -> np.ndarray:
        """The output matrix ``y = C x`` (``ny x nx``)."""
        c = np.zeros((self.ny, self.nx))
        for i, s in enumerate(self.output_indices):
            c[i, s] = 1.0
        return c

    def _points(self, x: np.ndarray, u: np.ndarray) -> Tuple[np.ndarray, np.ndarray, bool]:
        x2, single_x = vector_or_batch("x", x, self.nx)
        u2, single_u = vector_or_batch("u", u, self.nu)
        if u2.shape[0] == 1 and x2.shape[0] > 1:
            u2 = np.ascontiguousarray(np.broadcast_to(u2, (x2.shape[0], self.nu)))
        elif x2.shape[0] == 1 and u2.shape[0] > 1:
            x2 = np.ascontiguousarray(np.broadcast_to(x2, (u2.shape[0], self.nx)))
        if x2.shape[0] != u2.shape[0]:
            raise InputError(
                f"`x` and `u` must have as many rows, got {x2.shape[0]} and {u2.shape[0]}."
            )
        return x2, u2, single_x and single_u

    def eval(self, x: Any, u: Any, params: Optional[Dict[str, float]] = None) -> Dict[str, Any]:
        """Everything at ``(x, u)``, as ``crane eval`` prints it: a dict of arrays ``M``,
        ``Cqd`` (``C(q, q') q'``), ``G``, ``f``, ``g``, ``xdot`` (``f + g u``), ``A``, ``B``
        and ``points`` (a dict: point name -> ``[x, y, z]``, world frame, z up).

        ``x`` is a state (``nx``) or a batch ``(n, nx)``, ``u`` an input (``nu``) or ``(n, nu)``
        (one of them may be single and is then used for every row); every array of a batch has
        a leading axis of length ``n``. ``params`` overrides parameters by name, checked
        against their admissible sets. The batch runs with the GIL released.
        """
        x2, u2, single = self._points(x, u)
        raw = _crane._eval(self.key, _numbers("params", params), x2.tobytes(), u2.tobytes(), x2.shape[0])
        out = {k: from_pair(v) for k, v in raw.items()}
        pts = out.pop("points")
        if single:
            out = {k: v[0] for k, v in out.items()}
            out["points"] = {name: pts[0, i] for i, name in enumerate(self.points)}
        else:
            out["points"] = {name: pts[:, i] for i, name in enumerate(self.points)}
        return out

    def linearize(
        self, x: Any, u: Any, params: Optional[Dict[str, float]] = None
    ) -> Tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ``x' = f(x) + g(x) u`` at ``(x, u)`` (paper eqs. 18-19), also over a
        batch (leading axis ``n``), with the GIL released."""
        x2, u2, single = self._points(x, u)
        a, b = (
            from_pair(p)
            for p in _crane._linearize(self.key, _numbers("params", params), x2.tobytes(), u2.tobytes(), x2.shape[0])
        )
        return (a[0], b[0]) if single else (a, b)

    def to_statespace(self, x: Any, u: Any, params: Optional[Dict[str, float]] = None):
        """The linearization at ``(x, u)`` as a ``control.StateSpace`` with the measured
        outputs (``C`` selects them, ``D = 0``); state, input and output names set."""
        try:
            import control
        except ImportError:
            raise ImportError(
                "Model.to_statespace needs python-control: pip install control."
            ) from None
        a, b = self.linearize(x, u, params)
        if a.ndim != 2:
            raise InputError("to_statespace takes one operating point, not a batch.")
        return control.ss(
            a, b, self.C, np.zeros((self.ny, self.nu)),
            states=list(self.states), inputs=self.input_names, outputs=list(self.outputs),
        )


def models() -> List[str]:
    """The keys of every model, in the order of ``crane models``."""
    return list(_crane._models())


_CACHE: Dict[str, Model] = {}


def model(key: Union[str, Model]) -> Model:
    """The model with command-line key ``key`` (``crane.model("tower")``)."""
    if isinstance(key, Model):
        return key
    if key not in _CACHE:
        _CACHE[key] = Model(key)
    return _CACHE[key]


def key_of(m: Union[str, Model]) -> str:
    """The key of a model given by key or as a ``Model``."""
    if isinstance(m, Model):
        return m.key
    if isinstance(m, str):
        return m
    raise InputError(f"a model is a key such as \"tower\" or a crane.Model, got {m!r}.")

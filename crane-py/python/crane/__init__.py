"""crane: the dynamics and nonlinear H-infinity control of underactuated cranes, from Python.

Every crane of the repository's ``model/`` folder is compiled into the package::

    import crane
    crane.models()                       # ['boom', 'double-pendulum', ..., 'tower', ...]
    tower = crane.model("tower")
    tower.states, tower.parameters       # names; (name, default, unit, admissible, doc)
    out = tower.eval(x, u)               # M, Cqd, G, f, g, xdot, A, B, points (numpy)
    A, B = tower.linearize(X, U)         # X: (n, 8), U: (n, 2): a batch, GIL released
    run = crane.simulate("tower", test=1, controller={"rho": 30})
    run.t, run.x, run.u, run.summary     # the command line's run
    mc = crane.montecarlo("tower", runs=1000, spread=20, test=1, seed=5, executor=pool)
    P, K = crane.riccati.hinf(A, B, L, Q, r, rho)

Errors are ``crane.InputError`` (a ``ValueError``) and ``crane.ComputationError`` (a
``RuntimeError``), with the command line's sentences.
"""

from . import riccati
from ._crane import ComputationError, InputError
from ._model import Coordinate, Input, Model, Parameter, model, models
from ._runs import (
    LAWS,
    CompareResult,
    Controller,
    MonteCarloResult,
    SimulationResult,
    compare,
    montecarlo,
    montecarlo_runs,
    simulate,
    tests,
    retune,
    tune,
)

__all__ = [
    "InputError",
    "ComputationError",
    "Model",
    "Parameter",
    "Input",
    "Coordinate",
    "models",
    "model",
    "simulate",
    "SimulationResult",
    "tests",
    "compare",
    "retune",
    "CompareResult",
    "LAWS",
    "montecarlo",
    "montecarlo_runs",
    "MonteCarloResult",
    "tune",
    "Controller",
    "riccati",
]

"""Optimal control on a model's implicit DAE: trajectory optimization and
excitation tracking with Ipopt.

    problem = OptimalControlProblem(model, t_final=FreeTime(0.05, 1.0), intervals=25)
    problem.set_bounds("height", 0.14, 0.16)
    problem.set_initial("height", 0.15); problem.set_final("height", 0.14)
    problem.minimize_final_time()
    solution = problem.solve()            # builds the NLP and the solver once
    problem.set_final("height", 0.145)
    again = problem.solve()               # numbers only: nothing is rebuilt

    results = solve_many(recipe, arguments)   # a batch on a process pool or a Dask cluster
"""

from .batch import BatchResult, solve_many
from .goals import Effort, Endpoint, FinalTime, Goal, Integral, Tracking
from .problem import FreeTime, OptimalControlProblem
from .settings import SolverSettings
from .solution import Solution, SolveError
from .static_guess import StaticGuess, StaticGuessError
from .transcriptions import (HermiteSimpson, MultipleShooting, Radau, Transcription,
                             Trapezoidal)

__all__ = [
    "OptimalControlProblem", "FreeTime", "Solution", "SolveError",
    "Goal", "FinalTime", "Integral", "Effort", "Tracking", "Endpoint",
    "Transcription", "Trapezoidal", "HermiteSimpson", "Radau", "MultipleShooting",
    "SolverSettings", "solve_many", "BatchResult", "StaticGuess", "StaticGuessError",
]

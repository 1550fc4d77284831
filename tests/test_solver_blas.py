"""The threads of CasADi's bundled BLAS (Ipopt's MUMPS): one by default once
ocp builds an Ipopt solver, unless the user chose (symmuscle.solver_blas)."""

import os
import subprocess
import sys

import pytest

from symmuscle import solver_blas

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

pytestmark = pytest.mark.skipif(solver_blas.bundled_blas() is None,
                                reason="this CasADi build bundles no OpenBLAS")

SOLVE_AND_REPORT = """
from ocp.reference_problems import hanging_muscle_problem
from symmuscle import solver_blas
before = solver_blas.threads()
hanging_muscle_problem(intervals=4).solve(quiet=True)
print(before, solver_blas.threads())
"""

#: Ipopt (and its MUMPS and BLAS) loaded by the user before ocp's first solve.
IPOPT_FIRST = """
import casadi as ca
x = ca.SX.sym("x")
ca.nlpsol("s", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"print_time": 0,
          "ipopt": {"print_level": 0, "sb": "yes"}})(x0=0)
from ocp.reference_problems import hanging_muscle_problem
from symmuscle import solver_blas
hanging_muscle_problem(intervals=4).solve(quiet=True)
print(len(solver_blas._loaded_copies()), solver_blas.threads(),
      solver_blas.bundled_blas()._name in solver_blas._loaded_copies())
"""


def _run(script, environment):
    env = {k: v for k, v in os.environ.items() if k not in solver_blas.THREAD_VARIABLES}
    env.update(environment, PYTHONPATH=ROOT)
    out = subprocess.run([sys.executable, "-c", script], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=300, check=True)
    return out.stdout.split()


def _threads_around_a_solve(environment):
    before, after = (int(v) for v in _run(SOLVE_AND_REPORT, environment)[-2:])
    return before, after


CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
several_cores = pytest.mark.skipif(CORES < 2, reason="one usable core: one BLAS thread anyway")


@several_cores
def test_a_solve_leaves_one_blas_thread():
    before, after = _threads_around_a_solve({})
    assert before == CORES and after == 1       # OpenBLAS starts with one per usable core


@several_cores
@pytest.mark.parametrize("variable", ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"])
def test_the_environment_variable_is_the_users_choice(variable):
    assert _threads_around_a_solve({variable: "2"}) == (2, 2)


@several_cores
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/maps")
def test_the_copy_set_is_the_one_ipopt_loaded_first():
    """Wheels hold the library under three names, as copies: the one set must
    be the copy MUMPS uses, also when Ipopt was loaded before ocp's solve."""
    assert _run(IPOPT_FIRST, {})[-3:] == ["1", "1", "True"]


def test_set_threads_is_applied_and_validated():
    previous = solver_blas.threads()
    try:
        assert solver_blas.set_threads(1) is True and solver_blas.threads() == 1
        for bad in (0, -2, 1.5, True, "1"):
            with pytest.raises(ValueError, match=r"count must be an integer in \[1, inf\)"):
                solver_blas.set_threads(bad)
        assert solver_blas.threads() == 1
    finally:
        solver_blas.set_threads(previous)

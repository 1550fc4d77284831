"""``solve(derivatives='pointwise', threads=..., compiled=...)``: Ipopt's
Jacobian and Hessian assembled from the residual's per-point derivatives
are CasADi's (matrices at a point, solutions of whole solves), and bad
option values are refused by name."""

import shutil

import casadi as ca
import numpy as np
import pytest

import ocp
from ocp.compiled import compiled_point_functions, split_source
from ocp.pointwise import PointwiseDerivatives, point_functions
from ocp.reference_problems import hanging_muscle_problem
from ocp.settings import SolverSettings
from ocp.transcriptions import Transcription, Trapezoidal

needs_compiler = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")


class CubedStates(Trapezoidal):
    """Trapezoidal collocation whose states are ``s + s**3`` of the
    variables ``s``: a residual input that is not affine in the variables."""

    @staticmethod
    def _point_variables(disc, dae, tau, label):
        x, xdot, z, u = Transcription._point_variables(disc, dae, tau, label)
        return x + x ** 3, xdot, z, u


def casadi_derivatives(nlp):
    """CasADi's own Jacobian and upper Hessian of the NLP."""
    sigma, lam = nlp.symbols.sym("sigma"), nlp.symbols.sym("lam", nlp.g.numel())
    hess = ca.triu(ca.hessian(sigma * nlp.f + ca.dot(lam, nlp.g), nlp.w)[0])
    return (ca.Function("reference_jacobian", [nlp.w, nlp.P], [ca.jacobian(nlp.g, nlp.w)]),
            ca.Function("reference_hessian", [nlp.w, nlp.P, sigma, lam], [hess]))


@pytest.mark.parametrize("transcription", [
    "hermite_simpson", ocp.HermiteSimpson(symbols="MX"), ocp.Radau(2, symbols="MX"),
    CubedStates(symbols="SX"), CubedStates(symbols="MX")], ids=str)
def test_jacobian_and_hessian_are_casadis(transcription):
    problem = hanging_muscle_problem(intervals=4, transcription=transcription)
    built = problem.build()
    nlp = built["nlp"]
    rng = np.random.default_rng(1)
    w = built["w0"] * (1 + 0.05 * rng.standard_normal(built["w0"].size)) + \
        1e-3 * rng.standard_normal(built["w0"].size)
    sigma, lam = 0.7, rng.standard_normal(nlp.g.numel())
    derivatives = PointwiseDerivatives(nlp, point_functions(nlp.disc.residual_function))
    jac, hess = casadi_derivatives(nlp)
    ours_g, ours_jac = derivatives.jacobian()(w, built["p"])
    # the constraint values come from the per-point function, not from nlp.g
    np.testing.assert_allclose(np.asarray(ours_g).ravel(), nlp.evaluate(w, built["p"])[1],
                               rtol=1e-12, atol=1e-12)
    ours_hess = derivatives.hessian()(w, built["p"], sigma, lam)
    for ours, theirs in ((ours_jac, jac(w, built["p"])),
                         (ours_hess, hess(w, built["p"], sigma, lam))):
        theirs, ours = np.asarray(ca.densify(theirs)), np.asarray(ca.densify(ours))
        assert np.abs(theirs).max() > 0
        np.testing.assert_allclose(ours, theirs, rtol=1e-10, atol=1e-10 * np.abs(theirs).max())


def solved(transcription="hermite_simpson", **options):
    problem = hanging_muscle_problem(intervals=10, transcription=transcription)
    return problem, problem.solve(quiet=True, tolerance=1e-8, **options)


def assert_same_solution(solution, reference, problem):
    assert solution.iterations == reference.iterations
    assert solution.objective == pytest.approx(reference.objective, rel=1e-8)
    assert solution.t_final == pytest.approx(reference.t_final, rel=1e-8)
    for name in problem.dae.state_names + problem.dae.input_names:
        np.testing.assert_allclose(solution[name], reference[name], rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("options", [dict(), dict(scaling="nominal"),
                                     dict(scaling="nominal+constraints")], ids=str)
@pytest.mark.parametrize("transcription", ["hermite_simpson", ocp.Radau(symbols="MX")],
                         ids=str)
def test_a_pointwise_solve_finds_the_automatic_solution(transcription, options):
    problem, reference = solved(transcription, derivatives="automatic", **options)
    assert reference.stats["success"]
    _, solution = solved(transcription, derivatives="pointwise", threads=2, **options)
    assert_same_solution(solution, reference, problem)


@needs_compiler
def test_a_compiled_solve_finds_the_automatic_solution_and_reuses_the_library(
        tmp_path, monkeypatch):
    monkeypatch.setenv("SYMMUSCLE_CACHE_DIR", str(tmp_path))
    problem, reference = solved(ocp.HermiteSimpson(symbols="MX"), derivatives="automatic")
    _, solution = solved(ocp.HermiteSimpson(symbols="MX"), derivatives="pointwise",
                         compiled=True, threads=2)
    assert_same_solution(solution, reference, problem)
    libraries = sorted(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    _, again = solved(ocp.HermiteSimpson(symbols="MX"), derivatives="pointwise",
                      compiled=True)
    assert_same_solution(again, reference, problem)
    assert sorted(tmp_path.glob("*.so")) == libraries
    assert libraries[0].stat().st_mtime_ns == stamp        # loaded, not rebuilt


@needs_compiler
def test_compiled_point_functions_agree_with_casadis(tmp_path):
    residual = hanging_muscle_problem(intervals=2).build()["nlp"].disc.residual_function
    reference = point_functions(residual)
    compiled = compiled_point_functions(residual, True, ("-O1",), str(tmp_path))
    rng = np.random.default_rng(2)
    for mine, theirs in zip(compiled.functions(), reference.functions()):
        assert mine.n_out() == theirs.n_out()
        args = [rng.uniform(0.1, 0.9, theirs.nnz_in(i)) for i in range(theirs.n_in())]
        ours_out, casadi_out = mine.call(args), theirs.call(args)
        for k in range(theirs.n_out()):
            assert mine.sparsity_out(k) == theirs.sparsity_out(k)
            np.testing.assert_allclose(np.asarray(ca.densify(ours_out[k])),
                                       np.asarray(ca.densify(casadi_out[k])), rtol=1e-12,
                                       atol=1e-12)


def test_split_source_puts_registers_in_an_array_and_parts():
    x = ca.SX.sym("x", 3)
    function = ca.Function("f", [x], [ca.sin(x[0]) * x[1] + x[2] ** 2])
    generator = ca.CodeGenerator("f.c")
    generator.add(function)
    main, parts = split_source(generator.dump(), "lib")
    assert "casadi_real a0" not in main and len(parts) == 1
    assert "lib_casadi_f0_part0(arg, res, a);" in main
    assert "void lib_casadi_f0_part0(" in parts[0] and "a[0]" in parts[0]


@pytest.mark.parametrize("options, message", [
    (dict(derivatives="fast"), r"derivatives must be one of \('auto', 'automatic', 'pointwise'\)"),
    (dict(derivatives="pointwise", threads=0), r"threads must be an integer in \[1, inf\)"),
    (dict(derivatives="pointwise", threads=1.5), r"threads must be an integer"),
    (dict(derivatives="pointwise", threads=True), r"threads must be an integer"),
    (dict(derivatives="pointwise", compiled="yes"), r"compiled must be True or False"),
    (dict(derivatives="automatic", threads=2),
     r"threads=2 and compiled=False apply to derivatives='pointwise'"),
    (dict(derivatives="automatic", compiled=True), r"apply to derivatives='pointwise' only"),
])
def test_bad_derivative_options_are_refused_by_name(options, message):
    problem = hanging_muscle_problem(intervals=3)
    with pytest.raises(ValueError, match=message):
        problem.solve(quiet=True, **options)
    assert problem._nlp is None                      # refused before building anything


def test_other_derivative_settings_are_checked():
    with pytest.raises(ValueError, match="needs solver='ipopt'"):
        SolverSettings(solver="sqpmethod", derivatives="pointwise")
    with pytest.raises(ValueError, match="compile_flags must be a sequence of strings"):
        SolverSettings(derivatives="pointwise", compiled=True, compile_flags="-O1")
    with pytest.raises(ValueError, match="cache_dir must be a directory path"):
        SolverSettings(derivatives="pointwise", compiled=True, cache_dir=3)


def test_multiple_shooting_has_no_pointwise_derivatives():
    problem = hanging_muscle_problem(intervals=3)
    problem.transcription = ocp.MultipleShooting()
    problem.dae = problem.dae                           # same DAE (no algebraics)
    with pytest.raises(ValueError, match="needs a collocation transcription"):
        problem.solve(quiet=True, derivatives="pointwise")


def test_auto_derivatives_are_pointwise_where_they_apply():
    assert SolverSettings().derivatives == "auto"
    assert SolverSettings().resolved_derivatives(collocation=True) == "pointwise"
    assert SolverSettings().resolved_derivatives(collocation=False) == "automatic"
    assert SolverSettings(solver="sqpmethod").resolved_derivatives(True) == "automatic"
    assert SolverSettings(derivatives="automatic").resolved_derivatives(True) == "automatic"
    with pytest.raises(ValueError, match=r"threads=2 and compiled=False need pointwise "
                                         r"derivatives.*no residual points"):
        SolverSettings(threads=2).resolved_derivatives(collocation=False)


def test_auto_derivatives_solve_multiple_shooting_automatically():
    problem = hanging_muscle_problem(intervals=3)
    problem.transcription = ocp.MultipleShooting()
    solution = problem.solve(quiet=True, tolerance=1e-6)
    assert solution.stats["success"]
    with pytest.raises(ValueError, match="need pointwise derivatives"):
        problem.solve(quiet=True, threads=2)

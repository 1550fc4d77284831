"""Ipopt's constraint Jacobian and Lagrangian Hessian assembled from the
model residual's per-point derivatives (``solve(derivatives='pointwise')``).

The residual ``F(xdot, x, z, u, p, t) = 0`` holds at every residual point of
a transcription; stacked, its inputs are a matrix ``V(w, P)`` with one
column ``v_k`` per point (decision variables, parameters, times).  CasADi's
own derivatives of the NLP differentiate the mapped residual by directional
sweeps, every direction through all of ``F``.  Here ``F`` is differentiated
once, symbolically, at one point: its sparse Jacobian ``J(v) = dF/dv`` and
the sparse Hessian ``H(v, l) = d2(l'F)/dv2`` keep only the structural
nonzeros (the squat model's 23 x 57 Jacobian has 146).  Mapped over the
points (serially or on ``threads`` threads, in CasADi's virtual machine or
as compiled C, :mod:`ocp.compiled`), they give

* ``jac_g``: the other constraints' Jacobian (CasADi's AD) and, in the
  residual's rows, ``blockdiag(J_k) dV/dw``;
* ``hess_lag``: the Hessian of ``sigma f + lambda' g`` without the
  residual (CasADi's AD), plus ``dV/dw' blockdiag(H_k(v_k, lambda_k)) dV/dw``
  and, where ``V`` is not affine in ``w``, the curvature of ``V`` weighted
  by ``J_k' lambda_k``.

These are the NLP's exact derivatives, assembled differently: a solve takes
the same iterates as with CasADi's, to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca

from symmuscle.evaluation import Symbolic

from .transcriptions import point_inputs

if TYPE_CHECKING:
    from .nlp import TranscribedNLP
    from .settings import SolverSettings


@dataclass
class PointFunctions:
    """The per-point residual and its sparse Jacobian, ``v -> (F(v), J(v))``
    (the residual comes with the Jacobian at no extra cost: ``jac_g`` takes
    the constraint values from it), and the full (symmetric) sparse Hessian
    of ``l' F`` with the gradient it differentiates, ``(v, l) -> (H, J' l)``
    (``None`` when not needed)."""

    jacobian: ca.Function
    hessian: ca.Function | None = None

    def hessian_alone(self) -> ca.Function:
        """``(v, l) -> H`` without the gradient, pruned from an SX Hessian; a
        compiled one is only wrapped.  Worth its build where the gradient is
        a large part of the work: the muscle laws alone (a third of it,
        :mod:`ocp.inverse.derivatives`), not a model residual (1-2 %)."""
        kind = ca.SX if self.hessian.is_a("SXFunction") else ca.MX
        v, l = (kind.sym(self.hessian.name_in(i), self.hessian.sparsity_in(i))
                for i in range(2))
        return ca.Function("point_hessian_alone", [v, l], [self.hessian(v, l)[0]],
                           ["v", "multipliers"], ["H"])

    def functions(self) -> list[ca.Function]:
        """The functions that exist (for code generation)."""
        return [f for f in (self.jacobian, self.hessian) if f is not None]


def point_functions(residual: ca.Function, hessian: bool = True) -> PointFunctions:
    """The per-point functions of ``residual`` (a CasADi function of the
    DAE's residual signature, column-vector inputs), in SX, of one stacked
    input column ``v``."""
    inputs = [ca.SX.sym(residual.name_in(i), residual.sparsity_in(i))
              for i in range(residual.n_in())]
    v = ca.vertcat(*[ca.vec(part) for part in inputs])
    offsets = [0]
    for part in inputs:
        offsets.append(offsets[-1] + part.numel())
    pieces = [ca.reshape(v[offsets[i]:offsets[i + 1]], *inputs[i].shape)
              for i in range(len(inputs))]
    value = ca.vec(residual.call(pieces)[0])
    jacobian = ca.jacobian(value, v)
    functions = PointFunctions(ca.Function("point_jacobian", [v], [value, jacobian], ["v"],
                                           ["F", "J"]))
    if hessian:
        multipliers = ca.SX.sym("multipliers", value.numel())
        second, first = ca.hessian(ca.dot(multipliers, value), v)
        functions.hessian = ca.Function("point_hessian", [v, multipliers], [second, first],
                                        ["v", "multipliers"], ["H", "gradient"])
    return functions


def stacked_inputs(nlp: TranscribedNLP) -> Symbolic:
    """``V``: the residual's inputs at the residual points, one column per
    point, rows in the residual's input order (as the transcription's
    mapped call passes them)."""
    disc = nlp.disc
    return ca.vertcat(*point_inputs(disc.residual_points, disc.residual_parameters))


def check_residual_points(nlp: TranscribedNLP) -> None:
    """``ValueError`` unless the NLP has residual points (collocation)."""
    if not nlp.disc.residual_points or nlp.disc.residual is None:
        raise ValueError("derivatives='pointwise' needs a collocation transcription "
                         "(residual points); multiple shooting has none")


def mapped(function: ca.Function, points: int, threads: int = 1) -> ca.Function:
    """``function`` mapped over ``points`` columns, serially or on ``threads``."""
    if threads > 1:
        return function.map(points, "thread", threads)
    return function.map(points, "serial")


def block_diagonal(symbols: type, blocks: Symbolic, sparsity: ca.Sparsity,
                   points: int) -> Symbolic:
    """The block-diagonal matrix of the ``points`` blocks of ``sparsity``
    side by side in ``blocks`` (a mapped call's output)."""
    pattern = ca.kron(ca.Sparsity.diag(points), sparsity)
    return symbols(pattern, blocks.nz[:])


def _expanded(function):
    """``function`` as an SX function when it can be expanded (its
    derivatives are then sparse and cheap), else itself."""
    try:
        return function.expand()
    except RuntimeError:
        return function


class PointwiseDerivatives:
    """Ipopt's ``jac_g`` and ``hess_lag`` functions of ``nlp`` (unscaled
    variables ``w``, parameters ``P``) from the per-point functions
    ``point`` (:func:`point_functions`, or their compiled versions).

    The rest of the NLP (objective, other constraints, the stacking ``V``),
    with the residual taken out, is expanded to SX and differentiated there."""

    def __init__(self, nlp: TranscribedNLP, point: PointFunctions, threads: int = 1):
        disc = nlp.disc
        check_residual_points(nlp)
        self.nlp, self.point, self.threads = nlp, point, threads
        self.n = len(disc.residual_points)
        self.start, self.stop = nlp.disc.residual_rows()
        ng = nlp.g.numel()
        self.other_rows = list(range(self.start)) + list(range(self.stop, ng))
        g = nlp.g
        if nlp.symbols is ca.MX:
            values = disc.residual_values          # (its vec is not a node of g)
            g = ca.graph_substitute(g, [values], [ca.MX.zeros(values.sparsity())])
        rest = _expanded(ca.Function("rest", [nlp.w, nlp.P],
                                     [nlp.f, g[self.other_rows], ca.vec(stacked_inputs(nlp))]))
        kind = ca.SX if rest.is_a("SXFunction") else ca.MX
        self.w, self.P = kind.sym("w", nlp.w.sparsity()), kind.sym("P", nlp.P.sparsity())
        self.f, self.g_other, self.V = rest(self.w, self.P)
        self.symbols = kind
        self._J = None

    def _stacked(self):
        """``V`` and ``dV/dw`` in the NLP's own symbols."""
        nlp = self.nlp
        stack = ca.Function("stack", [self.w, self.P],
                            [ca.reshape(self.V, -1, self.n), ca.jacobian(self.V, self.w)])
        return stack(nlp.w, nlp.P)

    def _residual_and_jacobian_blocks(self, V):
        """The residual at the points (one column per point) and
        ``blockdiag(J_k)`` (rows: residual rows; columns: stacked ``V``)."""
        values, blocks = mapped(self.point.jacobian, self.n, self.threads)(V)
        return values, block_diagonal(self.nlp.symbols, blocks,
                                       self.point.jacobian.sparsity_out(1), self.n)

    def jacobian(self) -> ca.Function:
        """``(w, P) -> (g, dg/dw)``; g's residual rows are the per-point
        function's residual values (not a second evaluation of the residual)."""
        nlp = self.nlp
        other_g, other = ca.Function("other_jacobian", [self.w, self.P],
                                     [self.g_other, ca.jacobian(self.g_other, self.w)]
                                     )(nlp.w, nlp.P)
        V, dV = self._stacked()
        values, blocks = self._residual_and_jacobian_blocks(V)
        g = ca.vertcat(other_g[:self.start], ca.vec(values), other_g[self.start:])
        jac = ca.vertcat(other[:self.start, :], ca.mtimes(blocks, dV), other[self.start:, :])
        return ca.Function("nlp_jac_g", [nlp.w, nlp.P], [g, jac], ["x", "p"], ["g", "jac"])

    def hessian(self) -> ca.Function:
        """``(w, P, sigma, lambda) -> triu(d2(sigma f + lambda' g)/dw2)``."""
        nlp, kind = self.nlp, self.nlp.symbols
        sigma, lam = kind.sym("lam_f"), kind.sym("lam_g", nlp.g.numel())
        lam_residual = lam[self.start:self.stop]
        s_sigma = self.symbols.sym("sigma")
        s_lam = self.symbols.sym("lam", len(self.other_rows))
        s_weights = self.symbols.sym("weights", self.V.numel())
        rest = s_sigma * self.f + ca.dot(s_lam, self.g_other)
        curvature = ca.hessian(ca.dot(s_weights, self.V), self.w)[0]
        affine = curvature.nnz() == 0
        second = ca.Function("other_hessian", [self.w, self.P, s_sigma, s_lam, s_weights],
                             [ca.hessian(rest, self.w)[0] + (0 if affine else curvature)])
        V, dV = self._stacked()
        rows = self.point.jacobian.size1_out(1)
        values, gradients = mapped(self.point.hessian, self.n, self.threads)(
            V, ca.reshape(lam_residual, rows, self.n))
        blocks = block_diagonal(kind, values, self.point.hessian.sparsity_out(0), self.n)
        # blockdiag(J_k)' lambda: the per-point gradients of l' F, stacked as V is
        weights = 0 if affine else ca.vec(gradients)
        hess = second(nlp.w, nlp.P, sigma, lam[self.other_rows], weights) + \
            ca.mtimes(dV.T, ca.mtimes(blocks, dV))
        return ca.Function("nlp_hess_l", [nlp.w, nlp.P, sigma, lam], [ca.triu(hess)],
                           ["x", "p", "lam_f", "lam_g"], ["hess"])


def _scaled(function, nlp, hessian, rows_scaled):
    """``function`` of the scaled variables ``w / D`` and parameters
    ``(P, D)`` (``scaling='nominal'``): ``dg/dx = dg/dw D`` and
    ``d2L/dx2 = D d2L/dw2 D``; with ``rows_scaled`` (``'nominal+constraints'``)
    the parameters are ``(P, D, G)`` and the constraints ``g / G``, so the
    Jacobian's rows are divided by ``G`` and the multipliers of ``g`` are
    ``lam / G``."""
    kind, n, nP, m = nlp.symbols, nlp.w.numel(), nlp.P.numel(), nlp.g.numel()
    x, PDG = kind.sym("x", n), kind.sym("p", nP + n + (m if rows_scaled else 0))
    P, D = PDG[:nP], PDG[nP:nP + n]
    G = PDG[nP + n:] if rows_scaled else ca.DM.ones(m)
    scale = ca.diag(D)
    if hessian:
        sigma, lam = kind.sym("lam_f"), kind.sym("lam_g", m)
        hess = function(D * x, P, sigma, lam / G)
        return ca.Function(function.name(), [x, PDG, sigma, lam],
                           [ca.mtimes(scale, ca.mtimes(hess, scale))],
                           function.name_in(), function.name_out())
    g, jac = function(D * x, P)
    jac = ca.mtimes(ca.diag(1 / G), ca.mtimes(jac, scale))
    return ca.Function(function.name(), [x, PDG], [g / G, jac],
                       function.name_in(), function.name_out())


def pointwise_options(nlp: TranscribedNLP, settings: SolverSettings) -> dict:
    """The ``nlpsol`` options ``jac_g`` and (with an exact Hessian)
    ``hess_lag`` for ``settings.derivatives == 'pointwise'``."""
    check_residual_points(nlp)
    exact = settings.nlpsol_options().get("ipopt", {}).get(
        "hessian_approximation", "exact") == "exact"
    if settings.compiled:
        from .compiled import compiled_point_functions

        point = compiled_point_functions(nlp.disc.residual_function, exact,
                                         settings.compile_flags, settings.cache_dir)
    else:
        point = point_functions(nlp.disc.residual_function, hessian=exact)
    derivatives = PointwiseDerivatives(nlp, point, settings.threads)
    functions = {"jac_g": derivatives.jacobian()}
    if exact:
        functions["hess_lag"] = derivatives.hessian()
    if settings.scaling != "none":
        rows_scaled = settings.scaling == "nominal+constraints"
        functions = {name: _scaled(f, nlp, name == "hess_lag", rows_scaled)
                     for name, f in functions.items()}
    return functions

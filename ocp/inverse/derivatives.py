"""Exact derivatives of the muscle-redundancy NLP from one point's muscle laws.

In :class:`~ocp.inverse.problem.MuscleRedundancyProblem`'s NLP all the
nonlinearity is in the muscles' laws at each point, ``y_k = P(v_k)``: the
activation rates, the tendon-force equilibrium residuals and the tensions
(``y``) from the activations, tendon forces, their rates, excitations, path
lengths and lengthening speeds (``v``).  The rest is linear:

* the stacked point inputs ``V = dV w + V0`` (the path lengths and speeds
  are numbers);
* the constraints ``g = G_w w + G_y vec(Y) + g0`` (equilibrium, equations of
  motion, Hermite-Simpson defects, initial activations);
* the objective is quadratic in ``w``.

So ``P``'s sparse Jacobian and Hessian are taken once, symbolically, at one
point (:func:`ocp.pointwise.point_functions`) and mapped over the points;

* ``jac_g = G_w + G_y blockdiag(J_k) dV`` (with ``g`` from the same call),
* ``hess_lag = sigma d2f + dV' blockdiag(H_k(v_k, mu_k)) dV`` with
  ``mu = G_y' lambda`` split per point,

where ``G_w``, ``G_y``, ``dV`` and ``d2f`` are sparse numbers.  These are
the NLP's exact derivatives; CasADi's own would differentiate the mapped
call by directional sweeps at every Ipopt iteration.
"""

from __future__ import annotations

import casadi as ca

from ..pointwise import PointFunctions, block_diagonal, mapped


class AffineParts:
    """``G_w``, ``G_y``, ``g0``, ``dV``, ``V0`` and ``d2f`` (module docstring)
    of an NLP given in MX, in the symbols ``w`` and ``Y`` (the latter standing
    for the point outputs): ``g(w, Y)``, ``V(w)`` (one column per point),
    ``f(w)``.  ``ValueError`` if ``g`` or ``V`` is not affine or ``f`` not
    quadratic (structurally)."""

    def __init__(self, w: ca.MX, Y: ca.MX, g: ca.MX, V: ca.MX, f: ca.MX):
        stacked = ca.vec(V)
        derivatives = {"dg/dw": ca.jacobian(g, w), "dg/dY": ca.jacobian(g, ca.vec(Y)),
                       "dV/dw": ca.jacobian(stacked, w),
                       "the objective's Hessian": ca.hessian(f, w)[0]}
        for what, value in derivatives.items():
            if ca.depends_on(value, w) or ca.depends_on(value, Y):
                raise ValueError(f"{what} is not constant: the muscle-redundancy NLP is not "
                                 "linear outside the muscle laws")
        numbers = ca.Function("affine_parts", [w, Y],
                              [*derivatives.values(), g, stacked])(
            ca.DM.zeros(w.sparsity()), ca.DM.zeros(Y.sparsity()))
        self.G_w, self.G_y, self.dV, self.d2f = numbers[:4]
        self.g0, self.V0 = ca.densify(numbers[4]), ca.densify(numbers[5])
        self.points = V.size2()
        self.rows = V.size1()


def derivative_functions(parts: AffineParts, point: PointFunctions) -> dict:
    """The ``nlpsol`` options ``jac_g`` and ``hess_lag`` (the NLP has no
    parameters) from :class:`AffineParts` and the per-point functions of the
    muscle laws (inputs ``v``, one column per point, in ``V``'s row order)."""
    n_w = parts.G_w.size2()
    x, p = ca.MX.sym("x", n_w), ca.MX.sym("p", 0)
    V = ca.reshape(ca.mtimes(parts.dV, x) + parts.V0, parts.rows, parts.points)
    values, blocks = mapped(point.jacobian, parts.points)(V)
    J = block_diagonal(ca.MX, blocks, point.jacobian.sparsity_out(1), parts.points)
    g = ca.mtimes(parts.G_w, x) + ca.mtimes(parts.G_y, ca.vec(values)) + parts.g0
    jac = parts.G_w + ca.mtimes(ca.mtimes(parts.G_y, J), parts.dV)
    jac_g = ca.Function("inverse_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac"])
    sigma, lam = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", parts.G_w.size1())
    outputs = point.jacobian.size1_out(0)
    mu = ca.reshape(ca.mtimes(parts.G_y.T, lam), outputs, parts.points)
    second = mapped(point.hessian_alone(), parts.points)(V, mu)
    H = block_diagonal(ca.MX, second, point.hessian.sparsity_out(0), parts.points)
    hess = sigma * parts.d2f + ca.mtimes(parts.dV.T, ca.mtimes(H, parts.dV))
    hess_lag = ca.Function("inverse_hess_lag", [x, p, sigma, lam], [ca.triu(hess)],
                           ["x", "p", "lam_f", "lam_g"], ["hess"])
    return {"jac_g": jac_g, "hess_lag": hess_lag}

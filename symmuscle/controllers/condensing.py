"""Condensing of the MPC's Gauss-Newton QP: the states eliminated by the
linearized dynamics.

At a plan ``(U, X)`` (excitations u_0 .. u_{N-1}, states x_1 .. x_N, x_0
given) the backward-Euler rows ``c_k(x_{k-1}, x_k, u_k)`` of step k, linearized,

    c_k + A_k dx_{k-1} + B_k dx_k + C_k du_k = 0,    dx_0 = 0,

give the state steps as an affine function of the excitation steps,
``dx_k = a_k + sum_{j <= k} S_kj du_j`` with

    a_k = -B_k^-1 (c_k + A_k a_{k-1}),
    S_kj = -B_k^-1 A_k S_{k-1,j} (j < k),    S_kk = -B_k^-1 C_k

(the implicit-function sensitivities of the backward-Euler step).  With the
least-squares residuals ``r_k(x_k, u_k, u_{k-1})`` linearized the same way,
the stacked residual is ``r + G dU`` after substitution, and the
Gauss-Newton QP in the excitations alone is

    min_dU  1/2 dU' H dU + grad' dU,   H = G'G,  grad = G'(r + R_x a),

with the bounds 0 <= U + dU <= 1: a dense QP of N n_u variables with box
bounds only (:mod:`.box_qp`).  This is the QP of the direct transcription
with the states eliminated, so its solution is the same step.
"""

from __future__ import annotations

import casadi as ca


def condense(dynamics_sparsity: list, residual_sparsity: list, n: int, nu: int,
             N: int) -> ca.Function:
    """The condensing as an SX function

    ``(c, A, B, C, r, Rx, Ru, Rp) -> (a, S, H, grad)``

    of the N stages' blocks side by side (``c`` n x N, ``A`` and ``B``
    n x nN, ``C`` n x n_uN; ``r`` n_r x N, ``Rx`` n_r x nN, ``Ru`` and ``Rp``
    (d r_k/d u_{k-1}) n_r x n_uN), with the sparsity patterns of the mapped
    stage functions' outputs (``dynamics_sparsity``: c, A, B, C;
    ``residual_sparsity``: r, Rx, Ru, Rp).  Outputs: ``a`` (n x N), ``S``
    (nN x n_uN, block lower triangular), the QP's ``H`` (dense) and ``grad``.
    """
    c, A, B, C = (ca.SX.sym(label, sp) for label, sp in zip("cABC", dynamics_sparsity))
    r, Rx, Ru, Rp = (ca.SX.sym(label, sp) for label, sp in
                     zip(("r", "Rx", "Ru", "Rp"), residual_sparsity))
    a_prev, S_prev = ca.SX(n, 1), ca.SX(n, nu * N)
    a_blocks, S_blocks, G_blocks, r_blocks = [], [], [], []
    for k in range(N):
        states, inputs = slice(k * n, (k + 1) * n), slice(k * nu, (k + 1) * nu)
        C_k = ca.SX(n, nu * N)
        C_k[:, inputs] = C[:, inputs]
        A_k = A[:, states]
        E = -ca.solve(B[:, states], ca.SX.eye(n)) @ ca.horzcat(c[:, k] + A_k @ a_prev,
                                                               A_k @ S_prev + C_k)
        a_k, S_k = E[:, 0], E[:, 1:]
        Ru_k = ca.SX(Ru.shape[0], nu * N)
        Ru_k[:, inputs] = Ru[:, inputs]
        if k > 0:
            Ru_k[:, k * nu - nu:k * nu] = Rp[:, inputs]
        G_blocks.append(Rx[:, states] @ S_k + Ru_k)
        r_blocks.append(r[:, k] + Rx[:, states] @ a_k)
        a_blocks.append(a_k)
        S_blocks.append(S_k)
        a_prev, S_prev = a_k, S_k
    G, r0 = ca.vertcat(*G_blocks), ca.vertcat(*r_blocks)
    H = ca.tril2symm(ca.tril(G.T @ G))        # only the lower triangle is computed
    return ca.Function("mpc_condense", [c, A, B, C, r, Rx, Ru, Rp],
                       [ca.horzcat(*a_blocks), ca.vertcat(*S_blocks), ca.densify(H),
                        G.T @ r0], ["c", "A", "B", "C", "r", "Rx", "Ru", "Rp"],
                       ["a", "S", "H", "grad"])

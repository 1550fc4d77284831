"""An independent computation of the shortest path over an ellipsoid, for the
tests of :class:`~symmuscle.model.RigidEllipsoid`: shooting with the geodesic
equation of the implicit surface (SciPy's ODE integrator and root finder), not
the surface-curve expansion of the model."""

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve


def _geodesic_rhs(dimensions):
    inverse2 = 1 / np.asarray(dimensions) ** 2

    def rhs(_, state):
        x, v = state[:3], state[3:]
        normal = x * inverse2
        curvature = np.dot(v * v, inverse2) / np.dot(normal, normal)
        return np.concatenate([v, -curvature * normal])
    return rhs


def _tangent_circle(p, dimensions):
    """(centre, two orthonormal vectors, radius) of the tangent points seen from
    ``p``, in the scaled space (unit sphere)."""
    q = np.asarray(p) / dimensions
    q2 = q @ q
    a = np.cross(q, [1.0, 0.0, 0.0] if abs(q[0]) < 0.9 * np.sqrt(q2) else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    return q / q2, a, np.cross(q / np.sqrt(q2), a), np.sqrt(1 - 1 / q2)


def shortest_path_by_shooting(p1, p2, dimensions, r1_guess, arc_guess):
    """(length, r1, r2, arc) of the wrapped path p1 -> r1 -> (geodesic) -> r2 -> p2,
    found by shooting from the tangent circle of ``p1`` (unknowns: the angle of
    r1 on it and the geodesic's length), started at the guesses; the end
    conditions are tangency of r2 -> p2 and a straight part leaving along the
    geodesic."""
    D = np.asarray(dimensions, dtype=float)
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    centre, a, b, radius = _tangent_circle(p1, D)
    y = np.asarray(r1_guess) / D - centre
    beta0 = np.arctan2(y @ b, y @ a)
    rhs = _geodesic_rhs(D)

    def shoot(unknowns):
        beta, arc = unknowns
        r1 = D * (centre + radius * (np.cos(beta) * a + np.sin(beta) * b))
        direction = (r1 - p1) / np.linalg.norm(r1 - p1)
        end = solve_ivp(rhs, (0, arc), np.concatenate([r1, direction]), method="DOP853",
                        rtol=1e-13, atol=1e-15).y[:, -1]
        return r1, end[:3], end[3:]

    def conditions(unknowns):
        _, r2, v2 = shoot(unknowns)
        to_end = p2 - r2
        normal = r2 / D ** 2
        return [np.dot(r2 / D, p2 / D) - 1,
                np.dot(normal / np.linalg.norm(normal), np.cross(v2, to_end / np.linalg.norm(to_end)))]

    solution, info, _, message = fsolve(conditions, [beta0, arc_guess], xtol=1e-13,
                                        full_output=True)
    if np.max(np.abs(info["fvec"])) > 1e-12:
        raise RuntimeError(f"shooting did not converge: {message}")
    r1, r2, _ = shoot(solution)
    arc = solution[1]
    return np.linalg.norm(r1 - p1) + arc + np.linalg.norm(p2 - r2), r1, r2, arc

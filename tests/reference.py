"""Plain-Python oracles for the laws, written from ``shared/spec/facts.md``
with ordinary ``if`` statements, independent of the CasADi implementation."""

import math


def hermite(knots, x):
    """ArtiSynth CubicHermiteSpline1d.evalY."""
    prev = 0
    for k, knot in enumerate(knots):
        if x >= knot[0]:
            prev = k
    x0, y0, dy0 = knots[prev]
    s = x - x0
    if s < 0 or prev == len(knots) - 1:
        return y0 + dy0 * s
    x1, y1, dy1 = knots[prev + 1]
    h = x1 - x0
    a2 = (-3 * y0 / h - 2 * dy0 + 3 * y1 / h - dy1) / h
    a3 = (2 * y0 / h + dy0 - 2 * y1 / h + dy1) / (h * h)
    return ((a3 * s + a2) * s + dy0) * s + y0


def linear_axial_material(l, ldot, l0, k, d):
    return k * (l - l0) + d * ldot


def simple_axial_muscle(l, ldot, l0, a, k, d, fmax, tau=0.0, unilateral=False):
    dl = 0.0 if (unilateral and l < l0) else l - l0
    if tau > 0:
        sgn = -1.0 if dl < 0 else 1.0
        if abs(dl) < tau:
            elastic = sgn * (k / tau) * dl * dl / 2
        else:
            elastic = sgn * (k * tau / 2 + (abs(dl) - tau) * k)
    else:
        elastic = k * dl
    return elastic + d * ldot + fmax * a


def ramp(l, lopt, lmax):
    if l <= lopt:
        return 0.0
    if l <= lmax:
        return (l - lopt) / (lmax - lopt)
    return 1.0


def constant_axial_muscle(ldot, a, fmax, pfrac, d, s=1.0):
    return s * (fmax * (a + pfrac) + d * ldot)


def linear_axial_muscle(l, ldot, a, fmax, lopt, lmax, pfrac, d, s=1.0):
    r = ramp(l, lopt, lmax)
    return s * (fmax * (r * a + r * pfrac) + d * ldot)


def peck_axial_muscle(l, ldot, a, fmax, lopt, lmax, tr, pfrac, d, s=1.0):
    lnf = (l - lopt * tr) / (lopt * (1 - tr))
    active = 0.5 * (1 + math.cos(2 * math.pi * lnf)) if 0.5 < lnf < 1.5 else 0.0
    return s * (fmax * (active * a + ramp(l, lopt, lmax) * pfrac) + d * ldot)


def blemker_axial_muscle(l, ldot, a, lmax, lopt, fmax, p1, p2, d):
    lam = l / lopt
    if l <= lopt:
        passive = 0.0
    elif l <= lmax:
        passive = p1 * (math.exp(p2 * (lam - 1)) - 1)
    else:
        p3 = p1 * p2 * math.exp(p2 * (lmax / lopt - 1))
        p4 = p1 * (math.exp(p2 * (lmax / lopt - 1)) - 1) - p3 * lmax / lopt
        passive = p3 * lam + p4
    if l < 0.4 * lopt or l > 1.6 * lopt:
        active = 0.0
    elif l <= 0.6 * lopt:
        active = 9 * (lam - 0.4) ** 2
    elif l < 1.4 * lopt:
        active = 1 - 4 * (1 - lam) ** 2
    else:
        active = 9 * (lam - 1.6) ** 2
    return fmax * (passive + a * active) + d * ldot


def blankevoort_ligament(l, ldot, k, slack, d, et=0.06):
    e = (l - slack) / slack
    edot = ldot / slack
    if e < 0:
        fk = 0.0
    elif e <= et:
        fk = k * e * e / (2 * et)
    else:
        fk = k * (e - et / 2)
    fd = d * edot if (e > 0 and edot > 0) else 0.0
    return fk + fd


def thelen_tendon(ltn, e0=0.04):
    e_toe = 99 * e0 * math.exp(3) / (166 * math.exp(3) - 67)
    k_lin = 0.67 / (e0 - e_toe)
    x = ltn - 1
    if x <= 0:
        return 0.0
    if x <= e_toe:
        return 0.33 / (math.exp(3) - 1) * (math.exp(3 * x / e_toe) - 1)
    return k_lin * (x - e_toe) + 0.33


def thelen_active(ln, gamma=0.45):
    return math.exp(-(ln - 1) ** 2 / gamma)


def thelen_passive(ln, kpe=5.0, e0m=0.6):
    if ln < 1:
        return 0.0
    return (math.exp(kpe * (ln - 1) / e0m) - 1) / (math.exp(kpe) - 1)


def thelen_force_velocity(vn, a, af=0.25, flen=1.4, threshold=0.99):
    alpha = 0.25 + 0.75 * a
    beta = alpha * (flen - 1) / (1 + 1 / af)

    def raw(v):
        if v < 0:
            return (alpha + v) / (alpha - v / af)
        return (beta + v * flen) / (beta + v)

    fvt = flen * threshold
    v_high = beta * (fvt - 1) / (flen - fvt)
    if vn < -alpha:
        return 0.0
    if vn > v_high:
        slope = beta * (flen - 1) / (beta + v_high) ** 2
        return fvt + slope * (vn - v_high)
    return raw(vn)


def rigid_tendon_muscle(l, ldot, a, curves, fo, lo, T, phi, vmax, beta, ignore_fv=False):
    """Equilibrium muscle with a rigid tendon; ``curves`` = (fL, fP, fV(vn, a))."""
    fl, fp, fv = curves
    lm = l - T
    H = lo * math.sin(phi)
    if H == 0:
        lf, c = lm, 1.0
    else:
        lf = math.sqrt(H * H + lm * lm)
        c = lm / lf
    if c < 0:
        return 0.0
    ln = lf / lo
    vn = ldot * c / (lo * vmax)
    mult = 1.0 if ignore_fv else fv(vn, a)
    return fo * (fl(ln) * mult * a + fp(ln) + beta * vn) * c

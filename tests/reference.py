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


def blemker_active(l, lopt=1.0):
    """Blemker active curve (manual eq. 4.9, ArtiSynth's squares), 0 outside [0.4, 1.6] lopt."""
    lam = l / lopt
    if l < 0.4 * lopt or l > 1.6 * lopt:
        return 0.0
    if l <= 0.6 * lopt:
        return 9 * (lam - 0.4) ** 2
    if l < 1.4 * lopt:
        return 1 - 4 * (1 - lam) ** 2
    return 9 * (lam - 1.6) ** 2


def blemker_passive(l, lopt=1.0, lmax=1.4, p1=0.05, p2=6.6):
    """Blemker passive curve (manual eq. 4.10): exponential, then its tangent beyond lmax."""
    lam = l / lopt
    if l <= lopt:
        return 0.0
    if l <= lmax:
        return p1 * (math.exp(p2 * (lam - 1)) - 1)
    p3 = p1 * p2 * math.exp(p2 * (lmax / lopt - 1))
    p4 = p1 * (math.exp(p2 * (lmax / lopt - 1)) - 1) - p3 * lmax / lopt
    return p3 * lam + p4


def blemker_axial_muscle(l, ldot, a, lmax, lopt, fmax, p1, p2, d):
    passive = blemker_passive(l, lopt, lmax, p1, p2)
    return fmax * (passive + a * blemker_active(l, lopt)) + d * ldot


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


# --- Millard2012 default knot tables (facts.md section 3), (x, y, dy/dx) ---------------------

MILLARD_ACTIVE_FORCE_LENGTH_KNOTS = (
    (0.4441, 0.0, 0.0), (0.73, 0.7673679999999999, 0.8616), (1.0, 1.0, 0.0),
    (1.8123, 0.0, 0.0))
MILLARD_PASSIVE_FORCE_LENGTH_KNOTS = (
    (1.0, 0.0, 0.0), (1.0181511604389806, 6.684166233890829e-4, 0.10534249211050925),
    (1.035, 0.00349999999999997, 0.2),
    (1.3848040888589446, 0.2383687475707826, 1.5695245928119066),
    (1.7, 1.0, 2.857142857142857))
MILLARD_FORCE_VELOCITY_KNOTS = (
    (-1.0, 0.0, 0.01), (-0.9, 0.012999999999999998, 0.25),
    (-0.3208421052631579, 0.2629717727300709, 0.7948374269005851), (0.0, 1.0, 5.0),
    (0.10597938144329894, 1.2062177027423617, 0.4019299987272502), (0.9, 1.392, 0.15),
    (1.0, 1.4, 0.01))
MILLARD_TENDON_FORCE_LENGTH_KNOTS = (
    (1.0, 0.0, 0.0), (1.0144772727272726, 0.16666666666666666, 15.48205489092198),
    (1.037121212121212, 0.6666666666666666, 28.06122448979592),
    (1.049, 1.0, 28.06122448979592))


def millard_active(ln):
    """fL: 0 outside the first and last knots, the spline between."""
    knots = MILLARD_ACTIVE_FORCE_LENGTH_KNOTS
    return hermite(knots, ln)


def millard_passive(ln):
    return hermite(MILLARD_PASSIVE_FORCE_LENGTH_KNOTS, ln)


def millard_force_velocity(vn):
    """fV: 0 for vn < -1, the spline with its linear continuation above 1."""
    if vn < -1:
        return 0.0
    return hermite(MILLARD_FORCE_VELOCITY_KNOTS, vn)


def millard_tendon(ltn):
    return hermite(MILLARD_TENDON_FORCE_LENGTH_KNOTS, ltn)


# --- DeGrooteFregly2016 with OpenSim's constants (facts.md section 6) -------------------------

DEGROOTE_ACTIVE_TERMS = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0))
DEGROOTE_FV_D = (-0.3211346127989808, -8.149, -0.374, 0.8825327733249912)
DEGROOTE_KPE = 4.0
DEGROOTE_TENDON_C = (0.2, 1.0, 0.2)


def degroote_active(ln, width_scale=1.0):
    x = (ln - 1) / width_scale + 1
    return sum(b1 * math.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2)
               for b1, b2, b3, b4 in DEGROOTE_ACTIVE_TERMS)


def degroote_force_velocity(vn):
    d1, d2, d3, d4 = DEGROOTE_FV_D
    return d1 * math.asinh(d2 * vn + d3) + d4


def degroote_passive(ln, e0=0.6):
    k = DEGROOTE_KPE
    offset = math.exp(k * (0.2 - 1) / e0)
    return (math.exp(k * (ln - 1) / e0) - offset) / (math.exp(k) - offset)


def degroote_tendon(ltn, tendon_strain=0.049):
    c1, c2, c3 = DEGROOTE_TENDON_C
    k_t = math.log((1 + c3) / c1) / (1 + tendon_strain - c2)
    return c1 * math.exp(k_t * (ltn - c2)) - c3


def degroote_activation_rate(e, a, tau_a=0.015, tau_d=0.060, b=0.1, tanh=math.tanh):
    """De Groote et al. (2016) activation dynamics as OpenSim's DeGrooteFregly2016Muscle:
    f = tanh(b (e - a))/2, z = 1/2 + 3a/2, adot = ((f + 1/2)/(tau_a z) + (1/2 - f) z/tau_d)(e - a).
    ``tanh`` may be ``casadi.tanh`` for a symbolic oracle."""
    f = 0.5 * tanh(b * (e - a))
    z = 0.5 + 1.5 * a
    return ((f + 0.5) / (tau_a * z) + (0.5 - f) * z / tau_d) * (e - a)

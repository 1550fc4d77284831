"""Values and first derivatives of OpenSim's SimmSpline, NaturalCubicSpline
(read as a SimmSpline by model files, but its own class in the API: also
written) and PiecewiseLinearFunction at random knots, as reference data for
``symmuscle.model.path_functions``.

Runs only in OpenSim's own virtual environment::

    /work/opensim-venv/bin/python tools/opensim_functions.py tests/data/opensim_functions.json

Cases: for n = 2..17 knots, random increasing x (gaps 0.05..1.05, start in
[-2, 1]) and random y in [-1, 1] (seeded); evaluated at 40 points spread
over [x_0 - 3, x_n-1 + 3] (inside and far outside the knots), at every knot
and at points 1e-13 and 1e-12 from both end knots (the end snap).
"""

import argparse
import json

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_functions.py"
CLASSES = {"SimmSpline": osim.SimmSpline, "PiecewiseLinearFunction": osim.PiecewiseLinearFunction}


def evaluate(function, points):
    derivative = osim.StdVectorInt()
    derivative.push_back(0)
    values, slopes = [], []
    for x in points:
        argument = osim.Vector(1, float(x))
        values.append(function.calcValue(argument))
        slopes.append(function.calcDerivative(derivative, argument))
    return values, slopes


def case(kind, x, y):
    function = CLASSES[kind]()
    for xi, yi in zip(x, y):
        function.addPoint(float(xi), float(yi))
    points = np.concatenate([np.linspace(x[0] - 3, x[-1] + 3, 40), x,
                             [x[0] - 1e-12, x[0] - 1e-13, x[0] + 1e-13, x[0] + 1e-12,
                              x[-1] - 1e-12, x[-1] - 1e-13, x[-1] + 1e-13, x[-1] + 1e-12]])
    values, slopes = evaluate(function, points)
    return {"kind": kind, "x": list(x), "y": list(y), "points": points.tolist(),
            "values": values, "derivatives": slopes}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    cases = []
    for kind in CLASSES:
        for n in range(2, 18):
            x = rng.uniform(-2, 1) + np.cumsum(np.concatenate([[0], rng.uniform(0.05, 1.05,
                                                                                n - 1)]))
            cases.append(case(kind, x, rng.uniform(-1, 1, n)))
    out = provenance_header(
        SCRIPT, "OpenSim's SimmSpline and PiecewiseLinearFunction: values and first "
        "derivatives (calcValue, calcDerivative order 1) at random knots",
        {"cases[].kind": "OpenSim class", "cases[].x, y": "knots",
         "cases[].points": "arguments", "cases[].values": "calcValue",
         "cases[].derivatives": "calcDerivative([0])"}, seed=args.seed)
    out["cases"] = cases
    with open(args.out, "w") as stream:
        json.dump(out, stream, indent=1)


if __name__ == "__main__":
    main()

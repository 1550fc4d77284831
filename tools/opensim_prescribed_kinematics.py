"""Reference data of how MocoInverse prescribes kinematics: OpenSim's 6 Hz
low-pass filter of a table (``TabOpLowPassFilter``) and the quintic
``GCVSpline`` (degree 5, zero error variance) that ``PositionMotion`` fits to
each coordinate, with its first and second derivatives, for
``ocp.inverse.kinematics``.

Runs only in OpenSim's own virtual environment::

    /work/opensim-venv/bin/python tools/opensim_prescribed_kinematics.py \
        tests/data/opensim_prescribed_kinematics.json

Cases (seeded): smooth signals (sums of sines plus a ramp) and noisy ones
sampled uniformly (51 samples over 1 s, as a 25-interval Hermite-Simpson
solution) and one non-uniform grid for the spline alone.  For each: the
filtered samples (cutoff 6 Hz; uniform grids only) and the spline of the
raw samples evaluated at 101 points inside the samples' range and at the
samples themselves.
"""

import argparse
import json

import numpy as np
import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_prescribed_kinematics.py"
CUTOFF_HZ = 6.0


def filtered(time, values, cutoff):
    """The column after ``TabOpLowPassFilter(cutoff)`` (padded, filtered, trimmed)."""
    table = osim.TimeSeriesTable(list(time))
    table.appendColumn("signal", osim.Vector(list(values)))
    processor = osim.TableProcessor(table)
    processor.append(osim.TabOpLowPassFilter(cutoff))
    out = processor.process()
    column = out.getDependentColumn("signal")
    return [column[i] for i in range(column.size())], list(out.getIndependentColumn())


def spline(time, values, points):
    """Values, first and second derivatives at ``points`` of the spline
    ``GCVSplineSet(table)`` fits (degree 5, error variance 0, as PositionMotion)."""
    table = osim.TimeSeriesTable(list(time))
    table.appendColumn("signal", osim.Vector(list(values)))
    splines = osim.GCVSplineSet(table)          # PositionMotion's: degree 5, variance 0
    function = splines.get("signal")
    first, second = osim.StdVectorInt(), osim.StdVectorInt()
    first.push_back(0)
    second.push_back(0)
    second.push_back(0)
    out = {"values": [], "first": [], "second": []}
    for x in points:
        argument = osim.Vector(1, float(x))
        out["values"].append(function.calcValue(argument))
        out["first"].append(function.calcDerivative(first, argument))
        out["second"].append(function.calcDerivative(second, argument))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    uniform = np.linspace(0.0, 1.0, 51)
    irregular = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, 28)]))
    cases = []
    for k in range(4):
        time = irregular if k == 3 else uniform
        amplitude, frequency, phase = rng.uniform(0.2, 1.5, 3), rng.uniform(0.3, 4.0, 3), \
            rng.uniform(0, 2 * np.pi, 3)
        values = rng.uniform(-1, 1) * time + sum(
            a * np.sin(2 * np.pi * f * time + p) for a, f, p in zip(amplitude, frequency, phase))
        if k == 1:
            values = values + 0.02 * rng.standard_normal(len(time))
        points = np.concatenate([np.linspace(time[0], time[-1], 101), time])
        case = {"time": time.tolist(), "values": values.tolist(), "points": points.tolist(),
                "spline": spline(time, values, points)}
        if k != 3:
            case["filtered"], case["filtered_time"] = filtered(time, values, CUTOFF_HZ)
        cases.append(case)
    header = provenance_header(
        SCRIPT, "OpenSim's low-pass filter of a table and the quintic GCVSpline of "
        "PositionMotion, as MocoInverse prescribes kinematics",
        {"cases": "list of {time, values: the samples; filtered, filtered_time: "
                  "TabOpLowPassFilter(cutoff_hz) of them (uniform cases); points; spline: "
                  "{values, first, second} of GCVSpline(5, time, values) at points}"},
        cutoff_hz=CUTOFF_HZ, seed=args.seed)
    with open(args.out, "w") as f:
        json.dump({**header, "cases": cases}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()

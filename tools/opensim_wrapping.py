"""Path lengths over wrap cylinders, spheres and ellipsoids as OpenSim 4.6 computes
them, as reference data for symmuscle's wrapping (symmuscle/model/wrapping*.py).

Runs only inside OpenSim's own virtual environment (never in the same process
as symmuscle's casadi). From the repository root::

    /path/to/opensim-venv/bin/python tools/opensim_wrapping.py --out tests/data/opensim_wrapping.json

Each case family is one model built here: every path point sits at the origin
of its own body on a FreeJoint (rotations 0), so setting a body's three
translations puts the point anywhere in ground; one wrap object (cylinder or
sphere) is fixed to ground with a translation, a body-fixed XYZ rotation and a
quadrant; a PathSpring runs through the points with one PathWrap and a range.
For random poses (fixed seed) the file records the point positions, the path
length OpenSim reports, and its current path: the ground positions of all
points including the two tangent (wrap) points, and each wrap point's arc.
"""

import argparse
import json
import math
import random

import opensim as osim
from opensim_provenance import provenance_header

SCRIPT = "tools/opensim_wrapping.py"
POSE = {"translation": [0.01, -0.02, 0.03], "xyz_body_rotation": [0.3, -0.2, 0.5]}
RADIUS = 0.05
SEED = 20261215
POSES_PER_FAMILY = 40
ELLIPSOID = (0.03, 0.04, 0.06)


def rotation(angles):
    """Body-fixed XYZ rotation matrix (rows) of ``angles``."""
    a, b, c = angles
    rx = [[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]]
    ry = [[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]]
    rz = [[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]]

    def mul(m, n):
        return [[sum(m[i][k] * n[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mul(mul(rx, ry), rz)


def to_ground(local):
    """A point given in the wrap frame, in ground."""
    R = rotation(POSE["xyz_body_rotation"])
    return [POSE["translation"][i] + sum(R[i][k] * local[k] for k in range(3))
            for i in range(3)]


def random_local_point(rng, kind, half_height, dimensions=None):
    """A point outside the surface, near it, in the wrap frame."""
    distance = rng.uniform(1.1 * RADIUS, 3.0 * RADIUS)
    if kind == "ellipsoid":
        while True:
            v = [rng.gauss(0, 1) for _ in range(3)]
            n = math.sqrt(sum(x * x for x in v))
            if n > 1e-3:
                scale = rng.uniform(1.1, 3.0)
                return [scale * d * x / n for d, x in zip(dimensions, v)]
    if kind == "cylinder":
        angle = rng.uniform(-math.pi, math.pi)
        return [distance * math.cos(angle), distance * math.sin(angle),
                rng.uniform(-half_height, half_height)]
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(x * x for x in v))
        if n > 1e-3:
            return [distance * x / n for x in v]


def build(surface, num_points, wrap_range):
    model = osim.Model()
    model.setName("wrap_reference")
    ground = model.getGround()
    bodies = []
    for k in range(num_points):
        body = osim.Body(f"b{k}", 1.0, osim.Vec3(0), osim.Inertia(1))
        model.addBody(body)
        model.addJoint(osim.FreeJoint(f"j{k}", ground, body))
        bodies.append(body)
    if surface["type"] == "cylinder":
        wrap = osim.WrapCylinder()
        wrap.set_length(surface["length"])
        wrap.set_radius(surface["radius"])
    elif surface["type"] == "sphere":
        wrap = osim.WrapSphere()
        wrap.set_radius(surface["radius"])
    else:
        wrap = osim.WrapEllipsoid()
        wrap.set_dimensions(osim.Vec3(*surface["dimensions"]))
    wrap.setName("surface")
    wrap.set_translation(osim.Vec3(*surface["translation"]))
    wrap.set_xyz_body_rotation(osim.Vec3(*surface["xyz_body_rotation"]))
    wrap.set_quadrant(surface["quadrant"])
    ground.addWrapObject(wrap)
    spring = osim.PathSpring("path", 0.1, 1.0, 0.0)
    path = spring.updGeometryPath()
    for k, body in enumerate(bodies):
        path.appendNewPathPoint(f"p{k}", body, osim.Vec3(0))
    path.addPathWrap(wrap)
    path_wrap = path.getWrapSet().get(0)
    path_wrap.set_range(0, wrap_range[0])
    path_wrap.set_range(1, wrap_range[1])
    model.addForce(spring)
    state = model.initSystem()
    return model, spring, state


def evaluate(model, spring, state, points):
    coordinates = model.getCoordinateSet()
    for k, p in enumerate(points):
        for i in range(3):
            coordinates.get(f"j{k}_coord_{i + 3}").setValue(state, p[i], False)
    model.realizePosition(state)
    length = spring.getLength(state)
    current = spring.getGeometryPath().getCurrentPath(state)
    path = []
    for i in range(current.getSize()):
        point = current.get(i)
        entry = {"position": [point.getLocationInGround(state)[j] for j in range(3)]}
        wrap_point = osim.PathWrapPoint.safeDownCast(point)
        if wrap_point:
            entry["arc"] = wrap_point.getWrapLength(state)
        path.append(entry)
    return length, path


def families():
    base = {"radius": RADIUS, **POSE}
    for quadrant in ["all", "x", "-x", "y", "-y"]:
        yield f"cylinder {quadrant}", {"type": "cylinder", "length": 0.4,
                                       "quadrant": quadrant, **base}, 2, [-1, -1], 0.1
    for quadrant in ["all", "x", "-y", "z", "-z"]:
        yield f"sphere {quadrant}", {"type": "sphere", "quadrant": quadrant, **base}, 2, \
            [-1, -1], 0.1
    yield "short cylinder", {"type": "cylinder", "length": 0.04, "quadrant": "all", **base}, \
        2, [-1, -1], 0.08
    for wrap_range in ([-1, -1], [2, 3], [1, 2], [3, 0]):
        yield f"four points range {wrap_range}", {"type": "cylinder", "length": 0.4,
                                                  "quadrant": "all", **base}, 4, wrap_range, 0.1
    for quadrant in ["all", "-y"]:
        yield f"ellipsoid {quadrant}", {"type": "ellipsoid", "dimensions": list(ELLIPSOID),
                                        "quadrant": quadrant, **POSE}, 2, [-1, -1], None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="tests/data/opensim_wrapping.json")
    args = parser.parse_args()
    rng = random.Random(SEED)
    cases = []
    for name, surface, num_points, wrap_range, half_height in families():
        model, spring, state = build(surface, num_points, wrap_range)
        poses = []
        for _ in range(POSES_PER_FAMILY):
            local = [random_local_point(rng, surface["type"], half_height,
                                        surface.get("dimensions"))
                     for _ in range(num_points)]
            points = [to_ground(p) for p in local]
            length, path = evaluate(model, spring, state, points)
            poses.append({"points": points, "length": length, "current_path": path})
        cases.append({"name": name, "surface": surface, "range": wrap_range, "poses": poses})
    document = provenance_header(
        SCRIPT,
        "OpenSim 4.6 path lengths of PathSprings with one PathWrap over a WrapCylinder or "
        "WrapSphere or WrapEllipsoid fixed to ground, at random point positions near the "
        "surface.",
        {"cases[].surface": "wrap object: type, radius, length (cylinder), dimensions "
                            "(ellipsoid semi-axes), translation, "
                            "xyz_body_rotation (body-fixed XYZ, rad), quadrant",
         "cases[].range": "PathWrap range (1-based point indices, < 1 = first/last)",
         "cases[].poses[].points": "ground positions of the path points (m)",
         "cases[].poses[].length": "GeometryPath length (m)",
         "cases[].poses[].current_path": "points of the current path in ground (m), wrap "
                                         "points with their stored arc length (m)"},
        seed=SEED)
    document["cases"] = cases
    with open(args.out, "w") as f:
        json.dump(document, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()

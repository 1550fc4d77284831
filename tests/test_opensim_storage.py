"""OpenSim .sto/.mot files (symmuscle.opensim_io.storage and .trajectory), checked against
OpenSim 4.6: tests/data/storage holds files OpenSim wrote (opensim_*), files
symmuscle wrote (symmuscle_*, tools/storage_samples.py) and, in
opensim_storage.json, what OpenSim reads from all of them
(tools/opensim_storage.py): values, metadata, radians after OpenSim's own
degree conversion with the leg model, and MocoTrajectory names.
"""

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symmuscle.opensim_io.storage import StorageTable, parse_storage, read_storage, write_storage
from symmuscle.opensim_io.trajectory import (opensim_paths, read_tracking_reference,
                                             symmuscle_names, write_simulation_sto,
                                             write_solution_sto)
from symmuscle.simulation.results import SimulationResult

DATA = Path(__file__).resolve().parent / "data" / "storage"
OPENSIM = json.loads((DATA / "opensim_storage.json").read_text())["files"]
LEG = {"pelvis_tx": "slider_x", "height": "slider_y", "hip_flexion_r": "hip"}


def nan_list(values):
    return [None if math.isnan(v) else float(v) for v in values]


class Leg:
    """A model-like object: the leg of tools/opensim_storage.py (kinds as in OpenSim)."""

    def joints(self):
        return [SimpleNamespace(name=j, coordinates=[SimpleNamespace(name=c, kind=k)])
                for c, j, k in (("pelvis_tx", "slider_x", "translational"),
                                ("height", "slider_y", "translational"),
                                ("hip_flexion_r", "hip", "rotational"))]

    def coordinates(self):
        return [c for joint in self.joints() for c in joint.coordinates]


# ---------------------------------------------------------------------------
# Reading what OpenSim writes, as OpenSim reads it
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(OPENSIM))
def test_values_read_exactly_as_opensim_reads_them(name):
    table = read_storage(DATA / name, to_radians=False)
    expected = OPENSIM[name]
    assert table.time.tolist() == expected["time"]
    assert ["time"] + table.labels == ["time"] + expected["labels"]
    for label in expected["labels"]:
        assert nan_list(table[label]) == expected["columns"][label], label


@pytest.mark.parametrize("name", sorted(OPENSIM))
def test_metadata_as_opensim_reads_it(name):
    table = read_storage(DATA / name, to_radians=False)
    expected = OPENSIM[name]["metadata"]
    for key, value in expected.items():
        if key == "header":          # OpenSim joins the name line and the free text
            assert "\n".join([table.name] + table.description).replace("\n", "") == \
                value.replace("\n", "")
        else:
            assert table.metadata[key] == value, key
    assert table.in_degrees == (expected["inDegrees"] == "yes")


def test_header_styles():
    storage = read_storage(DATA / "opensim_storage.mot", to_radians=False)
    assert storage.name == "Coordinates"
    assert storage.metadata["version"] == "1"
    assert storage.description == ["Units are S.I. units (second, meters, Newtons, ...)",
                                   "Angles are in degrees."]
    table = read_storage(DATA / "opensim_table.sto")
    assert table.name == "" and table.metadata["version"] == "3"
    assert table.metadata["OpenSimVersion"].startswith("4.6")
    moco = read_storage(DATA / "opensim_moco.sto")
    assert moco.moco_counts() == {"num_controls": 1, "num_derivatives": 0,
                                  "num_input_controls": 0, "num_multipliers": 0,
                                  "num_parameters": 0, "num_slacks": 0, "num_states": 7}


def radians_match(ours, theirs):
    """Our degree conversion and OpenSim's agree to the last bit or one ulp."""
    ours = np.asarray(ours, dtype=float)
    theirs = np.array([np.nan if v is None else v for v in theirs])
    same_nan = np.isnan(ours) == np.isnan(theirs)
    close = np.abs(ours - theirs) <= np.spacing(np.abs(theirs))
    return bool(np.all(same_nan) and np.all(close | np.isnan(theirs)))


@pytest.mark.parametrize("rotational", [Leg(), ["hip_flexion_r"],
                                        lambda label: "hip" in label])
@pytest.mark.parametrize("name", ["opensim_storage.mot", "opensim_degrees.sto",
                                  "symmuscle_storage.mot", "symmuscle_table.sto"])
def test_degrees_to_radians_as_opensim_converts_with_the_model(name, rotational):
    table = read_storage(DATA / name, rotational=rotational)
    expected = OPENSIM[name]["radians"]
    assert table.in_degrees
    for label in table.labels:
        assert radians_match(table[label], expected[label]), label
    assert table.converted == [label for label in table.labels if "hip_flexion_r" in label]


def test_inferred_rotational_columns_follow_the_naming_rule():
    """Without a model: coordinate paths are rotational unless named _tx/_ty/_tz;
    'height' is a translation OpenSim knows from the model only."""
    table = read_storage(DATA / "opensim_degrees.sto")
    assert table.converted == ["/jointset/slider_y/height/value",
                               "/jointset/slider_y/height/speed",
                               "/jointset/hip/hip_flexion_r/value",
                               "/jointset/hip/hip_flexion_r/speed"]
    plain = read_storage(DATA / "opensim_storage.mot")
    assert plain.converted == []            # plain labels need rotational=...
    raw = read_storage(DATA / "opensim_storage.mot", to_radians=False)
    assert np.array_equal(plain["hip_flexion_r"], raw["hip_flexion_r"])


# ---------------------------------------------------------------------------
# OpenSim reads what symmuscle writes
# ---------------------------------------------------------------------------

SYMMUSCLE = sorted(n for n in OPENSIM if n.startswith("symmuscle_"))


@pytest.mark.parametrize("name", SYMMUSCLE)
def test_opensim_reads_our_files_to_the_numbers_we_read(name):
    table = read_storage(DATA / name, to_radians=False)
    assert table.time.tolist() == OPENSIM[name]["time"]
    assert table.labels == OPENSIM[name]["labels"]
    for label in table.labels:
        assert nan_list(table[label]) == OPENSIM[name]["columns"][label]


@pytest.mark.parametrize("name", sorted(OPENSIM))
def test_the_storage_class_reads_every_file(name):
    """osim.Storage, which the GUI loads motions with, reads our files too."""
    storage = OPENSIM[name]["storage"]
    table = read_storage(DATA / name, to_radians=False)
    assert storage["labels"] == ["time"] + table.labels
    assert storage["size"] == len(table)
    assert storage["in_degrees"] == table.in_degrees
    assert storage["time"] == table.time.tolist()


@pytest.mark.parametrize("name", SYMMUSCLE)
def test_writing_opensims_numbers_reproduces_our_file_byte_for_byte(name, tmp_path):
    """The writer is unchanged since OpenSim read its output, and the text
    carries every bit of the doubles."""
    original = read_storage(DATA / name, to_radians=False)
    columns = {label: np.array([np.nan if v is None else v
                                for v in OPENSIM[name]["columns"][label]])
               for label in OPENSIM[name]["labels"]}
    extra = {k: v for k, v in original.metadata.items()
             if k not in ("inDegrees", "version", "nRows", "nColumns", "DataType")}
    style = "storage" if original.metadata["version"] == "1" else "table"
    path = write_storage(tmp_path / name, OPENSIM[name]["time"], columns, style=style,
                         name=original.name or None, metadata=extra,
                         description=original.description,
                         in_degrees=original.in_degrees, rotational=lambda label: False)
    assert path.read_text() == (DATA / name).read_text()


def test_our_degrees_convert_back_in_opensim_to_the_radians_we_wrote():
    t = np.array(OPENSIM["symmuscle_table.sto"]["time"])
    import sys
    sys.path.insert(0, str(DATA.parents[2] / "tools"))
    try:
        from storage_samples import leg_columns
    finally:
        sys.path.pop(0)
    for label, values in leg_columns(t).items():
        theirs = np.array(OPENSIM["symmuscle_table.sto"]["radians"][label])
        assert np.allclose(theirs, values, rtol=4e-16, atol=0), label


def test_moco_trajectory_reads_our_solution_with_states_and_controls():
    moco = OPENSIM["symmuscle_solution.sto"]["moco_trajectory"]
    assert moco["state_names"] == ["/jointset/slider/height/value",
                                   "/jointset/slider/height/speed",
                                   "/forceset/muscle/activation",
                                   "/forceset/muscle/normalized_tendon_force"]
    assert moco["control_names"] == ["/forceset/muscle"]
    ours = read_storage(DATA / "symmuscle_solution.sto")
    assert moco["time"] == ours.time.tolist()
    for group in ("states", "controls"):
        for label, values in moco[group].items():
            assert values == nan_list(ours[label])
    simulation = OPENSIM["symmuscle_simulation.sto"]["moco_trajectory"]
    assert simulation["state_names"] == ["/jointset/slider/pc0_x/value",
                                         "/jointset/slider/pc0_x/speed"]
    assert simulation["control_names"] == ["/forceset/mus0", "/forceset/mus1"]


def test_moco_accepts_our_arm_simulation_for_the_arm_model():
    """symmuscle_arm.sto: OpenSim's own arm simulation written by
    write_simulation_sto from symmuscle names; Moco finds it compatible with
    the arm model, and the path lengths at its states are the ones OpenSim
    recorded during the simulation (so every column went to the right state)."""
    check = OPENSIM["symmuscle_arm.sto"]["arm_model_check"]
    arm = json.loads((DATA.parent / "opensim_arm.json").read_text())["simulations"]["excited"]
    assert check["compatible"] and check["num_states_trajectory"] == len(arm["t"])
    for coordinate, values in check["coordinate_values"].items():
        assert values == arm["q"][coordinate]
    for muscle, lengths in check["lengths"].items():
        assert lengths == arm["length"][muscle]
    assert OPENSIM["symmuscle_arm.sto"]["moco_trajectory"]["control_names"] == [
        f"/forceset/{m}" for m in arm["excitations"]]


def test_solution_writer_on_a_fresh_solve(tmp_path):
    from ocp.reference_problems import hanging_muscle_problem
    solution = hanging_muscle_problem(intervals=8).solve(quiet=True)
    assert solution.success
    rename = {"height.value": "/jointset/slider/height/value",
              "muscle.excitation": "/forceset/muscle"}
    only = {"rename": rename, "muscles": []}         # no default muscle paths
    path = write_solution_sto(tmp_path / "s.sto", solution, **only)
    table = read_storage(path)
    assert table.labels == ["/jointset/slider/height/value", "/forceset/muscle"]
    assert table.moco_counts()["num_states"] == 1
    assert table.moco_counts()["num_controls"] == 1
    nodes = np.asarray(solution.is_node)
    assert np.array_equal(table.time, solution.time[nodes])
    assert np.array_equal(table["/forceset/muscle"], solution["muscle.excitation"][nodes])
    committed = read_storage(DATA / "symmuscle_solution.sto")
    assert np.allclose(table["/jointset/slider/height/value"],
                       committed["/jointset/slider/height/value"], atol=1e-8)
    every = read_storage(write_solution_sto(tmp_path / "a.sto", solution, **only,
                                            points="all"))
    assert np.array_equal(every.time, solution.time)
    with pytest.raises(ValueError,
                       match=r"no OpenSim path for \['height.speed', 'muscle.activation'"):
        write_solution_sto(tmp_path / "e.sto", solution, **only, unmapped="error")


# ---------------------------------------------------------------------------
# Names
# ---------------------------------------------------------------------------

ARM_NAMES = ["r_shoulder_elev.value", "r_elbow_flex.value", "r_shoulder_elev.speed",
             "r_elbow_flex.speed", "BIClong.activation", "TRIlong.normalized_tendon_force",
             "BIClong.excitation", "shoulder_motor.control", "BIClong.muscle_length",
             "box.position.x"]
ARM_JOINTS = {"r_shoulder_elev": "shoulder", "r_elbow_flex": "elbow"}


def test_opensim_paths_of_coordinates_muscles_and_controls():
    assert opensim_paths(ARM_NAMES, ARM_JOINTS) == {
        "r_shoulder_elev.value": "/jointset/shoulder/r_shoulder_elev/value",
        "r_elbow_flex.value": "/jointset/elbow/r_elbow_flex/value",
        "r_shoulder_elev.speed": "/jointset/shoulder/r_shoulder_elev/speed",
        "r_elbow_flex.speed": "/jointset/elbow/r_elbow_flex/speed",
        "BIClong.activation": "/forceset/BIClong/activation",
        "TRIlong.normalized_tendon_force": "/forceset/TRIlong/normalized_tendon_force",
        "BIClong.excitation": "/forceset/BIClong",
        "shoulder_motor.control": "/forceset/shoulder_motor",
    }


def test_opensim_paths_from_a_model_muscle_filter_and_rename():
    names = ["height.value", "hip_flexion_r.speed", "soleus_r.activation", "other.activation"]
    paths = opensim_paths(names, Leg(), muscles=["soleus_r"],
                          rename={"height.value": "/jointset/custom/height/value"})
    assert paths == {"height.value": "/jointset/custom/height/value",
                     "hip_flexion_r.speed": "/jointset/hip/hip_flexion_r/speed",
                     "soleus_r.activation": "/forceset/soleus_r/activation"}
    assert opensim_paths(["r_elbow_flex.value"]) == {}      # no joint known


def test_opensim_paths_errors():
    with pytest.raises(ValueError, match="same OpenSim path"):
        opensim_paths(["a.excitation", "a.control"])
    with pytest.raises(ValueError, match=r"coordinates must be a dict"):
        opensim_paths(["a.value"], coordinates=["a"])


def test_symmuscle_names_reverse_the_paths():
    paths = opensim_paths(ARM_NAMES, ARM_JOINTS)
    back = symmuscle_names(paths.values())
    assert {back[p]: p for p in paths.values()} == {
        n: p for n, p in paths.items() if not n.endswith(".control")} | {
        "shoulder_motor.excitation": "/forceset/shoulder_motor"}
    assert symmuscle_names(["/forceset/m"], control="control") == {"/forceset/m": "m.control"}
    assert symmuscle_names(["knee", "grf_vx"], ["knee"]) == {"knee": "knee.value",
                                                            "grf_vx": "grf_vx"}


def test_write_simulation_result_with_coordinates(tmp_path):
    t = np.linspace(0.0, 0.2, 5)
    names = ["r_shoulder_elev.value", "r_shoulder_elev.speed", "BIClong.activation",
             "box.position.x"]
    states = np.column_stack([np.sin(t), np.cos(t), 0.1 + t, t ** 2])
    inputs = np.column_stack([0.3 + 0 * t])
    result = SimulationResult(t, states, inputs, {}, names, ["BIClong.excitation"], {})
    path = write_simulation_sto(tmp_path / "r.sto", result, ARM_JOINTS)
    table = read_storage(path)
    assert table.labels == ["/jointset/shoulder/r_shoulder_elev/value",
                            "/jointset/shoulder/r_shoulder_elev/speed",
                            "/forceset/BIClong/activation", "/forceset/BIClong"]
    assert table.moco_counts()["num_states"] == 3
    assert np.array_equal(table["/jointset/shoulder/r_shoulder_elev/speed"], np.cos(t))
    kept = read_storage(write_simulation_sto(tmp_path / "k.sto", result, ARM_JOINTS,
                                             unmapped="keep"))
    assert "box.position.x" in kept and kept.moco_counts()["num_states"] == 4
    degrees = read_storage(write_simulation_sto(tmp_path / "d.sto", result, ARM_JOINTS,
                                                in_degrees=True), to_radians=False)
    assert np.allclose(degrees["/jointset/shoulder/r_shoulder_elev/value"],
                       np.degrees(np.sin(t)), rtol=1e-15)
    assert np.array_equal(degrees["/forceset/BIClong/activation"], 0.1 + t)


def test_tracking_reference_from_an_ik_file_in_degrees():
    times, columns = read_tracking_reference(DATA / "opensim_storage.mot",
                                             coordinates=Leg())
    expected = OPENSIM["opensim_storage.mot"]
    assert times.tolist() == expected["time"]
    assert list(columns) == ["pelvis_tx.value", "height.value", "hip_flexion_r.value"]
    for label in expected["labels"]:
        assert radians_match(columns[f"{label}.value"], expected["radians"][label])
    _, named = read_tracking_reference(DATA / "opensim_storage.mot", ["hip_flexion_r.value"],
                                       coordinates=list(LEG))
    assert radians_match(named["hip_flexion_r.value"], expected["radians"]["hip_flexion_r"])
    with pytest.raises(KeyError, match=r"no column for \['knee.value'\]"):
        read_tracking_reference(DATA / "opensim_storage.mot", ["knee.value"])


def test_tracking_reference_from_a_moco_file():
    times, columns = read_tracking_reference(DATA / "opensim_moco.sto")
    moco = OPENSIM["opensim_moco.sto"]["moco_trajectory"]
    assert times.tolist() == moco["time"]
    assert columns["hip_flexion_r.value"].tolist() == \
        moco["states"]["/jointset/hip/hip_flexion_r/value"]
    assert columns["soleus_r.excitation"].tolist() == moco["controls"]["/forceset/soleus_r"]


# ---------------------------------------------------------------------------
# Errors and properties
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("version=1\ntime\ta\n0\t1\n", "no 'endheader' line"),
    ("endheader\n\n", "no column labels"),
    ("endheader\ntime\ta\n0\t1\n0.1\n", r"line 4: 1 values, expected 2"),
    ("endheader\ntime\ta\n0\tx1\n", r"line 3: 'x1' is not a number"),
    ("nRows=3\nendheader\ntime\ta\n0\t1\n", r"nRows=3 but the file has 1 rows"),
    ("nColumns=two\nendheader\ntime\ta\n0\t1\n", r"nColumns='two' is not an integer"),
    ("endheader\ntime\ta\ta\n0\t1\t2\n", r"repeated column labels \['a'\]"),
])
def test_malformed_files_name_the_problem(text, message):
    with pytest.raises(ValueError, match=message):
        parse_storage(text, "f.sto")


def test_trailing_tabs_blank_lines_and_simm_counts():
    text = ("grf.mot\t\t\nversion=1\t\t\ndatarows 2\t\ndatacolumns 3\ninDegrees=yes\t\t\n"
            "endheader\t\t\n\ntime\tfx\tfy\t\n0\t1.5\t2\t\n\n0.1\t3\t4\n")
    table = parse_storage(text)
    assert table.name == "grf.mot" and table.in_degrees and table.converted == []
    assert table.labels == ["fx", "fy"] and table["fy"].tolist() == [2.0, 4.0]


def test_byte_order_mark_crlf_and_an_empty_table():
    table = parse_storage("\ufeffversion=3\r\nendheader\r\ntime\ta\r\n0\t1\r\n")
    assert table.metadata == {"version": "3"} and table["a"].tolist() == [1.0]
    empty = parse_storage("nRows=0\nendheader\ntime\ta\tb\n")
    assert len(empty) == 0 and empty.labels == ["a", "b"]


@pytest.mark.parametrize("kwargs, message", [
    ({"time": [0.0, 0.2, 0.1]}, "nondecreasing"),
    ({"columns": {"a\tb": [1, 2, 3]}}, "without tabs"),
    ({"columns": {"time": [1, 2, 3]}}, "'time' is written as the first column"),
    ({"columns": {"a": [1, 2]}}, "column 'a' has 2 values, time has 3"),
    ({"style": "csv"}, "style must be 'table' or 'storage'"),
    ({"metadata": {"inDegrees": "yes"}}, r"metadata \['inDegrees'\] are written"),
    ({"metadata": {"a b": "1"}}, "metadata must map names"),
    ({"description": ["x"]}, "only written in the 'storage' style"),
    ({"style": "storage", "name": "a=b"}, "name must be a non-empty line"),
])
def test_write_errors_name_the_argument(tmp_path, kwargs, message):
    arguments = {"time": [0.0, 0.1, 0.2], "columns": {"a": [1.0, 2.0, 3.0]}, **kwargs}
    time, columns = arguments.pop("time"), arguments.pop("columns")
    with pytest.raises(ValueError, match=message):
        write_storage(tmp_path / "x.sto", time, columns, **arguments)
    assert not (tmp_path / "x.sto").exists()


def test_rotational_as_a_string_is_an_error():
    with pytest.raises(ValueError, match="got the string 'hip'"):
        parse_storage("inDegrees=yes\nendheader\ntime\thip\n0\t1\n", rotational="hip")


FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=6).map(sorted),
       st.data(), st.sampled_from(["table", "storage"]))
def test_write_read_round_trip_is_exact(tmp_path_factory, times, data, style):
    n = len(times)
    columns = {f"/forceset/m{j}/activation": np.array(data.draw(
        st.lists(FLOATS, min_size=n, max_size=n))) for j in range(2)}
    path = write_storage(tmp_path_factory.mktemp("rt") / "x.sto", times, columns, style=style)
    table = read_storage(path)
    assert isinstance(table, StorageTable) and table.time.tolist() == times
    for label, values in columns.items():
        assert nan_list(table[label]) == nan_list(values)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-20.0, 20.0), min_size=1, max_size=8))
def test_degrees_round_trip_within_rounding(tmp_path_factory, angles):
    t = np.arange(len(angles), dtype=float)
    path = write_storage(tmp_path_factory.mktemp("deg") / "d.mot", t,
                         {"knee.value": angles, "pelvis_tx.value": angles},
                         in_degrees=True)
    table = read_storage(path)
    assert table.converted == ["knee.value"]
    assert np.allclose(table["knee.value"], angles, rtol=1e-15, atol=1e-300)
    assert table["pelvis_tx.value"].tolist() == [float(a) for a in angles]

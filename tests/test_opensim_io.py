"""Importing muscles from OpenSim model files (symmuscle.opensim_io).

The reference files in tests/data/osim were written by OpenSim 4.6 itself
(tools/opensim_models.py, run in OpenSim's own environment); expected.json
holds what OpenSim's getters and equilibrateMuscles report for them.
"""

import json
import math
import textwrap
import warnings
from pathlib import Path

import pytest

from symmuscle import (DeGrooteFregly2016AxialMuscle, Millard2012AxialMuscle,
                       Thelen2003AxialMuscle)
from symmuscle.opensim_io import (OPENSIM_DEFAULTS, OsimImportWarning, muscle_from_osim,
                                  read_osim_muscles)

DATA = Path(__file__).resolve().parent / "data" / "osim"
EXPECTED = json.loads((DATA / "expected.json").read_text())["models"]

# The mapping, written out independently of the module (OpenSim -> symmuscle).
COMMON = {
    "max_isometric_force": "max_iso_force",
    "optimal_fiber_length": "opt_fibre_length",
    "tendon_slack_length": "tendon_slack_length",
    "pennation_angle_at_optimal": "opt_pennation_angle",
    "max_contraction_velocity": "max_contraction_velocity",
    "ignore_tendon_compliance": "rigid_tendon",
}
MAPPING = {
    "Millard2012EquilibriumMuscle": (Millard2012AxialMuscle, {
        **COMMON, "fiber_damping": "fibre_damping"}),
    "Thelen2003Muscle": (Thelen2003AxialMuscle, {
        **COMMON, "FmaxTendonStrain": "fmax_tendon_strain",
        "FmaxMuscleStrain": "fmax_muscle_strain", "KshapeActive": "k_shape_active",
        "KshapePassive": "k_shape_passive", "Af": "af", "Flen": "flen",
        "fv_linear_extrap_threshold": "fv_linear_extrap_threshold"}),
    "DeGrooteFregly2016Muscle": (DeGrooteFregly2016AxialMuscle, {
        **COMMON, "fiber_damping": "fibre_damping",
        "tendon_strain_at_one_norm_force": "tendon_strain_at_one_norm_force",
        "passive_fiber_strain_at_one_norm_force": "passive_fibre_strain_at_one_norm_force",
        "active_force_width_scale": "active_force_width_scale",
        "activation_time_constant": "activation_time_constant",
        "deactivation_time_constant": "deactivation_time_constant",
        "activation_dynamics_smoothing": "activation_dynamics_smoothing",
        "ignore_passive_fiber_force": "ignore_passive_fibre_force"}),
}
ALL_MUSCLES = [(file, name) for file, muscles in EXPECTED.items() for name in muscles]


@pytest.fixture(scope="module")
def imported():
    """file -> name -> OsimMuscle, and the warnings issued while reading."""
    result, caught = {}, {}
    for file in EXPECTED:
        with warnings.catch_warnings(record=True) as records:
            warnings.simplefilter("always")
            muscles = read_osim_muscles(DATA / file)
        result[file] = {m.name: m for m in muscles}
        caught[file] = [r for r in records if issubclass(r.category, OsimImportWarning)]
    return result, caught


def muscle(imported, file, name):
    return imported[0][file][name]


def test_every_muscle_of_every_file_is_read_in_file_order(imported):
    for file, muscles in EXPECTED.items():
        assert list(imported[0][file]) == list(muscles)


@pytest.mark.parametrize("file, name", ALL_MUSCLES)
def test_properties_are_mapped_as_opensim_reports_them(imported, file, name):
    expected = EXPECTED[file][name]
    m = muscle(imported, file, name)
    material_class, mapping = MAPPING[expected["class"]]
    assert m.opensim_class == expected["class"]
    assert type(m.material) is material_class
    for opensim_name, symmuscle_name in mapping.items():
        value = getattr(m.material, symmuscle_name)
        assert value == expected["properties"][opensim_name], opensim_name
        assert m.opensim_properties[opensim_name] == expected["properties"][opensim_name]
    if expected["class"] == "DeGrooteFregly2016Muscle":
        mode = expected["properties"]["tendon_compliance_dynamics_mode"]
        assert m.material.tendon_force_state is (mode == "implicit")
    assert m.activation_dynamics is not expected["properties"]["ignore_activation_dynamics"]
    assert m.activation_time_constant == expected["properties"]["activation_time_constant"]
    assert m.deactivation_time_constant == \
        expected["properties"]["deactivation_time_constant"]


def test_the_files_exercise_non_default_values_and_switches(imported):
    # Guard against a reference file that would make the mapping test vacuous.
    assert muscle(imported, "millard.osim", "millard_rigid").material.rigid_tendon
    assert muscle(imported, "millard.osim", "millard_compliant").material.fibre_damping == 0.05
    assert muscle(imported, "thelen_degroote.osim", "degroote_implicit").material \
        .tendon_force_state
    assert muscle(imported, "thelen_degroote.osim", "degroote_explicit").material \
        .ignore_passive_fibre_force
    thelen = muscle(imported, "thelen_degroote.osim", "thelen").material
    assert (thelen.flen, thelen.af, thelen.fv_linear_extrap_threshold) == (1.5, 0.3, 0.9)


@pytest.mark.parametrize("file, name", ALL_MUSCLES)
def test_path_points(imported, file, name):
    m = muscle(imported, file, name)
    expected = EXPECTED[file][name]["path_points"]
    assert len(m.path_points) == len(expected) == 2
    for point, reference in zip(m.path_points, expected):
        frame, location = point                       # unpacks as (frame, location)
        assert frame == reference["frame"]
        assert location == tuple(reference["location"])
        assert point.name == reference["name"]
        assert point.socket == reference["socket"]
    assert m.unsupported_path == [] and m.path_is_supported


def test_defaults_are_opensims_for_properties_missing_from_the_file(imported):
    text = (DATA / "defaults.osim").read_text()
    for absent in ("max_isometric_force", "fiber_damping", "FmaxTendonStrain",
                   "tendon_compliance_dynamics_mode", "fv_linear_extrap_threshold"):
        assert f"<{absent}>" not in text
    millard = muscle(imported, "defaults.osim", "millard_default")
    thelen = muscle(imported, "defaults.osim", "thelen_default")
    degroote = muscle(imported, "defaults.osim", "degroote_default")
    # OpenSim's defaults, not ArtiSynth's (fibre damping 0, threshold 0.99).
    assert millard.material.fibre_damping == 0.1
    assert thelen.material.fv_linear_extrap_threshold == 0.95
    assert degroote.material.tendon_force_state is False
    assert "fiber_damping" in millard.defaulted and "Flen" in thelen.defaulted
    # The hard-coded table agrees with OpenSim's getters.
    for m in (millard, thelen, degroote):
        reported = EXPECTED["defaults.osim"][m.name]["properties"]
        for name, value in OPENSIM_DEFAULTS[m.opensim_class].items():
            assert reported[name] == value, (m.opensim_class, name)


@pytest.mark.parametrize("file, name", [("thelen_degroote.osim", "thelen"),
                                        ("defaults.osim", "thelen_default")])
def test_thelen_static_tendon_force_equals_opensims(imported, file, name):
    reference = EXPECTED[file][name]["equilibrium"]
    material = muscle(imported, file, name).material
    lm, force, residual = material.static_solve_function()(
        reference["length"], 0.0, reference["activation"])
    assert abs(float(residual)) < 1e-10
    # README: the imported muscles match equilibrateMuscles to 4e-11
    assert float(force) == pytest.approx(reference["tendon_force"], rel=1e-9)
    assert float(lm) == pytest.approx(reference["fiber_length_along_tendon"], rel=1e-9)


@pytest.mark.parametrize("name", ["degroote_implicit", "degroote_explicit"])
def test_degroote_static_tendon_force_equals_opensims(imported, name):
    # Same curves as OpenSim: the imported material reproduces its equilibrium.
    reference = EXPECTED["thelen_degroote.osim"][name]["equilibrium"]
    material = muscle(imported, "thelen_degroote.osim", name).material
    _, force, _ = material.static_solve_function()(
        reference["length"], 0.0, reference["activation"])
    assert float(force) == pytest.approx(reference["tendon_force"], rel=1e-9)


def test_rigid_tendon_millard_force_equals_opensims(imported):
    reference = EXPECTED["millard.osim"]["millard_rigid"]["equilibrium"]
    material = muscle(imported, "millard.osim", "millard_rigid").material
    force = material.compute_f(reference["length"], 0.0, 0.0, reference["activation"])
    assert force == pytest.approx(reference["tendon_force"], rel=1e-12)


def test_customised_millard_curves_are_read_without_warnings(imported):
    caught = imported[1]
    assert caught["millard.osim"] == []
    custom = muscle(imported, "millard.osim", "millard_custom_curves")
    assert custom.material.opensim_curves
    assert (custom.material.active_min_norm_fibre_length,
            custom.material.active_max_norm_fibre_length,
            custom.material.tendon_strain_at_one_norm_force) == (0.5, 1.7, 0.06)
    for name in ("millard_compliant", "millard_rigid", "millard_custom_curves"):
        assert not any("Curve" in key for key in muscle(imported, "millard.osim", name).ignored)
    assert caught["thelen_degroote.osim"] == [] and caught["defaults.osim"] == []


@pytest.mark.parametrize("file, name", [("millard.osim", "millard_compliant"),
                                        ("millard.osim", "millard_custom_curves"),
                                        ("defaults.osim", "millard_default")])
def test_millard_static_tendon_force_equals_opensims(imported, file, name):
    reference = EXPECTED[file][name]["equilibrium"]
    material = muscle(imported, file, name).material
    lm = material.compute_lm_with_constant_vm(reference["length"], 0.0, reference["activation"])
    force = material.tendon_force(reference["length"], lm)
    fo = material.max_iso_force
    assert abs(force - reference["tendon_force"]) <= 1e-6 * fo
    assert lm == pytest.approx(reference["fiber_length_along_tendon"], abs=1e-6)


def test_ignored_lists_what_the_material_does_not_represent(imported):
    ignored = muscle(imported, "millard.osim", "millard_compliant").ignored
    assert "min_control" in ignored and "default_activation" not in ignored
    for used in ("minimum_activation", "activation_time_constant", "max_isometric_force",
                 "fiber_damping"):
        assert used not in ignored, used
    degroote = muscle(imported, "thelen_degroote.osim", "degroote_implicit").ignored
    assert "activation_time_constant" not in degroote


def test_muscle_from_osim(imported):
    implicit = muscle_from_osim(muscle(imported, "thelen_degroote.osim", "degroote_implicit"))
    assert implicit.name == "degroote_implicit"
    assert implicit.material == muscle(imported, "thelen_degroote.osim",
                                       "degroote_implicit").material
    assert implicit.internal_states() == ["activation", "normalized_tendon_force"]
    assert (implicit.activation_time_constant, implicit.deactivation_time_constant,
            implicit.activation_smoothing) == (0.02, 0.07, 0.2)
    explicit = muscle_from_osim(muscle(imported, "thelen_degroote.osim", "degroote_explicit"))
    assert explicit.internal_states() == ["muscle_length"]
    # Millard2012 and Thelen2003: OpenSim's own activation law, as the file has it.
    millard = muscle(imported, "millard.osim", "millard_compliant")
    imported_millard = muscle_from_osim(millard)
    assert imported_millard.internal_states() == ["activation", "muscle_length"]
    assert imported_millard.opensim_activation
    assert (imported_millard.activation_time_constant,
            imported_millard.deactivation_time_constant,
            imported_millard.minimum_activation) == (0.012, 0.05, 0.02)
    off = muscle_from_osim(millard, activation_dynamics=False)
    assert off.internal_states() == ["muscle_length"]
    rigid = muscle_from_osim(muscle(imported, "millard.osim", "millard_rigid"))
    rigid.set_excitation(0.6)
    assert rigid.compute_f(0.18) == pytest.approx(150.0, rel=1e-12)


def test_names_select_and_order_muscles():
    muscles = read_osim_muscles(DATA / "thelen_degroote.osim",
                                names=["degroote_explicit", "thelen"])
    assert [m.name for m in muscles] == ["degroote_explicit", "thelen"]
    assert [m.name for m in read_osim_muscles(DATA / "thelen_degroote.osim", "thelen")] \
        == ["thelen"]
    with pytest.raises(ValueError, match=r"no muscle named 'biceps'.*'thelen'"):
        read_osim_muscles(DATA / "thelen_degroote.osim", names=["biceps"])


# ---------------------------------------------------------------------------
# Hand-written files
# ---------------------------------------------------------------------------

PATH = """<GeometryPath name="path"><PathPointSet><objects>
  <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame>
    <location>0 0 0</location></PathPoint>
  <PathPoint name="i"><socket_parent_frame>/bodyset/body</socket_parent_frame>
    <location>0.1 0 0</location></PathPoint>
  {extra}</objects></PathPointSet></GeometryPath>"""


def osim_file(tmp_path, forces, name="model.osim"):
    path = tmp_path / name
    path.write_text('<?xml version="1.0" encoding="UTF-8" ?>\n'
                    '<OpenSimDocument Version="40600"><Model name="m">'
                    f'<ForceSet name="forceset"><objects>{forces}</objects></ForceSet>'
                    '</Model></OpenSimDocument>')
    return path


def muscle_xml(cls="Thelen2003Muscle", name="mus", properties="", extra_path=""):
    return f'<{cls} name="{name}">{PATH.format(extra=extra_path)}{properties}</{cls}>'


def test_error_for_xml_that_cannot_be_parsed(tmp_path):
    path = tmp_path / "broken.osim"
    path.write_text("<OpenSimDocument><Model name='m'><ForceSet>")
    with pytest.raises(ValueError, match="broken.osim: not readable as XML"):
        read_osim_muscles(path)


def test_error_for_a_file_that_is_not_a_model(tmp_path):
    path = tmp_path / "setup.xml"
    path.write_text("<OpenSimDocument><AnalyzeTool name='a'/></OpenSimDocument>")
    with pytest.raises(ValueError, match="setup.xml: not an OpenSim model file"):
        read_osim_muscles(path)


@pytest.mark.parametrize("properties, message", [
    ("<max_isometric_force>lots</max_isometric_force>",
     "Thelen2003Muscle 'mus': property <max_isometric_force> must be a number, got 'lots'"),
    ("<Af>nan</Af>", r"property <Af> must be a number, got 'nan'"),
    ("<ignore_tendon_compliance>maybe</ignore_tendon_compliance>",
     r"property <ignore_tendon_compliance> must be true or false"),
    ("<pennation_angle_at_optimal>2.0</pennation_angle_at_optimal>",
     r"property <pennation_angle_at_optimal> = 2.0 is not accepted: .*\[0.0, pi/2\)"),
    ("<Flen>1.05</Flen>", r"Thelen2003Muscle 'mus': .*fv_linear_extrap_threshold"),
])
def test_error_names_file_muscle_and_property(tmp_path, properties, message):
    path = osim_file(tmp_path, muscle_xml(properties=properties))
    with pytest.raises(ValueError, match=message) as error:
        read_osim_muscles(path)
    assert str(path) in str(error.value)


def test_error_for_an_unknown_tendon_compliance_mode(tmp_path):
    path = osim_file(tmp_path, muscle_xml(
        "DeGrooteFregly2016Muscle",
        properties="<tendon_compliance_dynamics_mode>sideways"
                   "</tendon_compliance_dynamics_mode>"))
    with pytest.raises(ValueError, match=r"<tendon_compliance_dynamics_mode> must be "
                                         r"'implicit' or 'explicit', got 'sideways'"):
        read_osim_muscles(path)


def test_error_for_a_bad_path_point_location(tmp_path):
    bad = ('<PathPoint name="p"><socket_parent_frame>/ground</socket_parent_frame>'
           '<location>0 1</location></PathPoint>')
    path = osim_file(tmp_path, muscle_xml(extra_path=bad))
    with pytest.raises(ValueError, match=r"PathPoint 'p': <location> must be three "
                                         r"numbers, got '0 1'"):
        read_osim_muscles(path)


def test_unsupported_muscle_class_is_named_when_asked_for(tmp_path):
    rigid = ('<RigidTendonMuscle name="rtm"><max_isometric_force>10</max_isometric_force>'
             '</RigidTendonMuscle>')
    path = osim_file(tmp_path, muscle_xml() + rigid)
    with pytest.raises(ValueError, match=r"'rtm' is a RigidTendonMuscle, which is not "
                                         r"supported \(supported classes: "
                                         r"Millard2012EquilibriumMuscle"):
        read_osim_muscles(path, names=["rtm"])
    with pytest.warns(OsimImportWarning, match=r"skipped .*'rtm' \(RigidTendonMuscle\)"):
        muscles = read_osim_muscles(path)
    assert [m.name for m in muscles] == ["mus"]


def test_repeated_muscle_names_warn_and_the_first_is_read(tmp_path):
    path = osim_file(tmp_path, muscle_xml(properties="<Af>0.3</Af>") + muscle_xml())
    with pytest.warns(OsimImportWarning, match="used more than once.*'mus'"):
        (m,) = read_osim_muscles(path)
    assert m.material.af == 0.3


def test_conditional_and_moving_path_points_are_flagged(tmp_path):
    extra = ('<ConditionalPathPoint name="c"><socket_parent_frame>/ground'
             '</socket_parent_frame></ConditionalPathPoint>'
             '<MovingPathPoint name="mv"><socket_parent_frame>/ground'
             '</socket_parent_frame></MovingPathPoint>')
    path = osim_file(tmp_path, muscle_xml(extra_path=extra))
    (m,) = read_osim_muscles(path)
    assert [p.name for p in m.path_points] == ["o", "i"]
    assert m.unsupported_path == [("ConditionalPathPoint", "c"), ("MovingPathPoint", "mv")]
    assert not m.path_is_supported
    with pytest.raises(ValueError, match=r"'mus': unsupported path elements: "
                                         r"ConditionalPathPoint 'c', MovingPathPoint 'mv'"):
        read_osim_muscles(path, strict=True)


def test_millard_curve_properties_are_read_and_checked(tmp_path):
    undamped = ('<fiber_damping>0</fiber_damping>'
                '<ActiveForceLengthCurve name="a"><minimum_value>0.1</minimum_value>'
                '</ActiveForceLengthCurve><ForceVelocityCurve name="f">'
                '<concentric_slope_at_vmax>0.125</concentric_slope_at_vmax>'
                '<eccentric_slope_at_vmax>0.074999999999999997</eccentric_slope_at_vmax>'
                '</ForceVelocityCurve>')
    path = osim_file(tmp_path, muscle_xml("Millard2012EquilibriumMuscle",
                                          properties=undamped))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (m,) = read_osim_muscles(path)
    assert not any("Curve" in key for key in m.ignored)
    assert (m.material.active_minimum_value, m.material.fv_concentric_slope_at_vmax) == \
        (0.1, 0.125)
    assert not m.material.is_damped()
    # OpenSim demands all three optional passive-curve properties or none.
    custom = ('<FiberForceLengthCurve name="p"><curviness>0.5</curviness>'
              '</FiberForceLengthCurve>')
    path = osim_file(tmp_path, muscle_xml("Millard2012EquilibriumMuscle",
                                          properties=custom), "custom.osim")
    with pytest.raises(ValueError, match=r"'mus'.*all together"):
        read_osim_muscles(path)
    bad = ('<TendonForceLengthCurve name="t"><strain_at_one_norm_force>x'
           '</strain_at_one_norm_force></TendonForceLengthCurve>')
    path = osim_file(tmp_path, muscle_xml("Millard2012EquilibriumMuscle",
                                          properties=bad), "bad.osim")
    with pytest.raises(ValueError, match=r"TendonForceLengthCurve/strain_at_one_norm_force"):
        read_osim_muscles(path)


def test_opensim_3_path_points_with_a_body_element(tmp_path):
    old = ('<Thelen2003Muscle name="old"><GeometryPath><PathPointSet><objects>'
           '<PathPoint name="a"><location> 1 2 3 </location><body>r_femur</body></PathPoint>'
           '</objects></PathPointSet></GeometryPath>'
           '<max_isometric_force>250</max_isometric_force></Thelen2003Muscle>')
    path = tmp_path / "old.osim"
    path.write_text(f'<OpenSimDocument Version="30000"><Model name="m"><ForceSet>'
                    f'<objects>{old}</objects></ForceSet></Model></OpenSimDocument>')
    (m,) = read_osim_muscles(path)
    assert list(m.path_points[0]) == ["r_femur", (1.0, 2.0, 3.0)]
    assert m.material.max_iso_force == 250.0
    assert math.isclose(m.material.fmax_tendon_strain, 0.04)


def test_module_docstring_example_runs(monkeypatch, capsys):
    import symmuscle.opensim_io as opensim_io
    code = opensim_io.__doc__.split("::\n", 1)[1].split("\nProperty mapping")[0]
    monkeypatch.chdir(DATA.parent.parent.parent)
    namespace = {}
    exec(compile(textwrap.dedent(code), "opensim_io docstring", "exec"), namespace)
    assert namespace["result"] is not None
    assert "thelen Thelen2003Muscle 600.0" in capsys.readouterr().out

"""Robustness of material properties and attribute names: bad values and
misspelled names are refused with an error that says what is allowed, and the
old value is kept."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import symmuscle as sm
from symmuscle import materials
from symmuscle.attributes import OPENSIM_NAMES
from symmuscle.controllers import make_controller
from symmuscle.materials.millard2012 import OptionalProperty
from symmuscle.model import AxialSpring, FrameMarker, MechModel, Muscle, Particle, RigidBody

MATERIAL_CLASSES = [getattr(materials, n) for n in materials.__all__
                    if isinstance(getattr(materials, n), type)
                    and issubclass(getattr(materials, n), materials.AxialMaterial)
                    and getattr(materials, n) not in (materials.AxialMaterial,
                                                      materials.ScaledMuscleMaterial,
                                                      materials.TendonMaterial,
                                                      materials.EquilibriumAxialMuscle)]

FLOAT_PROPERTIES = [(cls, name) for cls in MATERIAL_CLASSES
                    for name, d in cls.property_descriptors().items() if d.kind is float]
SWITCHES = [(cls, name) for cls in MATERIAL_CLASSES
            for name, d in cls.property_descriptors().items() if d.kind is bool]


def test_every_concrete_material_is_covered():
    assert len(MATERIAL_CLASSES) >= 12
    assert len(FLOAT_PROPERTIES) >= 66 and len(SWITCHES) >= 10


@pytest.mark.parametrize("cls, name", FLOAT_PROPERTIES,
                         ids=[f"{c.__name__}.{n}" for c, n in FLOAT_PROPERTIES])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1.5", True, None, [1.0, 2.0],
                                 np.array([1.0, 2.0])], ids=repr)
def test_float_properties_refuse_non_finite_and_non_numbers(cls, name, bad):
    if bad is None and isinstance(cls.property_descriptors()[name], OptionalProperty):
        pytest.skip("None means 'not set' for an optional property (OpenSim's fitted value)")
    material = cls()
    old = getattr(material, name)
    with pytest.raises(ValueError) as info:
        setattr(material, name, bad)
    message = str(info.value)
    assert f"{cls.__name__}.{name}" in message and "must be" in message
    assert getattr(material, name) == old
    with pytest.raises(ValueError):
        material.set_properties(**{name: bad})
    assert getattr(material, name) == old


@pytest.mark.parametrize("cls, name", SWITCHES, ids=[f"{c.__name__}.{n}" for c, n in SWITCHES])
@pytest.mark.parametrize("bad", ["False", "True", 0, 1, 0.0, None, ca.SX.sym("s")], ids=repr)
def test_switches_accept_only_booleans(cls, name, bad):
    material = cls()
    old = getattr(material, name)
    with pytest.raises(ValueError, match=f"{cls.__name__}.{name}"):
        setattr(material, name, bad)
    assert getattr(material, name) is old
    setattr(material, name, np.bool_(not old))
    assert getattr(material, name) is (not old)


def test_numbers_of_numpy_and_casadi_are_accepted():
    m = sm.LinearAxialMaterial()
    m.stiffness = np.float32(2.5)
    assert m.stiffness == 2.5 and isinstance(m.stiffness, float)
    m.stiffness = np.array(3)
    m.damping = ca.DM(0.25)
    assert (m.stiffness, m.damping) == (3.0, 0.25)


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_finite_values_are_accepted_exactly_inside_the_range(value):
    m = sm.Millard2012AxialMuscle()
    allowed = type(m).opt_pennation_angle.allowed
    if 0 <= value < math.pi / 2:
        m.opt_pennation_angle = value
        assert m.opt_pennation_angle == value
    else:
        with pytest.raises(ValueError, match=r"\[0.0, pi/2\)"):
            m.opt_pennation_angle = value
    assert allowed.contains(value) == (0 <= value < math.pi / 2)


def test_range_says_infinity_is_excluded_unless_allowed():
    assert str(materials.Range(0.0)) == "[0.0, inf)"
    assert not materials.Range(0.0).contains(math.inf)
    with_inf = materials.Range(0.0, infinite=True)
    assert with_inf.contains(math.inf) and str(with_inf) == "[0.0, inf]"
    assert not with_inf.contains(math.nan)


# -- attribute names ----------------------------------------------------------------
@pytest.mark.parametrize("opensim, ours", [
    ("max_isometric_force", "max_iso_force"), ("optimal_fiber_length", "opt_fibre_length"),
    ("fiber_damping", "fibre_damping"), ("pennation_angle_at_optimal", "opt_pennation_angle"),
    ("ignore_tendon_compliance", "rigid_tendon")])
def test_opensim_names_on_a_material_name_ours(opensim, ours):
    m = sm.Millard2012AxialMuscle()
    before = m.properties()
    with pytest.raises(AttributeError, match=f"OpenSim's '{opensim}' is '{ours}' here"):
        setattr(m, opensim, 1.0)
    assert m.properties() == before and opensim not in vars(m)
    assert OPENSIM_NAMES[opensim] == ours


def test_misspelled_and_artisynth_names_suggest_the_property():
    m = sm.Thelen2003AxialMuscle()
    with pytest.raises(AttributeError, match="did you mean 'max_iso_force'"):
        m.max_iso_forse = 10.0
    with pytest.raises(AttributeError, match="ArtiSynth's 'maxIsoForce' is 'max_iso_force'"):
        m.maxIsoForce = 10.0
    with pytest.raises(AttributeError, match="American spelling"):
        m.opt_fiber_length = 0.1
    with pytest.raises(AttributeError, match="settable attributes are"):
        m.zzz = 1
    m.max_iso_force = 10.0          # known names still work
    assert m.max_iso_force == 10.0


def test_component_names_are_checked():
    muscle = Muscle("m")
    muscle.set_material(sm.Millard2012AxialMuscle())
    with pytest.raises(AttributeError, match="property of the material; set "
                                             "muscle.material.max_iso_force"):
        muscle.max_isometric_force = 500.0
    with pytest.raises(AttributeError, match="use set_excitation"):
        muscle.excitation = 0.5
    with pytest.raises(AttributeError, match="opposite meaning"):
        muscle.ignore_activation_dynamics = True
    with pytest.raises(AttributeError, match="'rest_length' here"):
        AxialSpring("s").resting_length = 0.1
    with pytest.raises(AttributeError, match="did you mean 'mass'"):
        Particle("p", 1.0).masss = 2.0
    with pytest.raises(AttributeError, match="use set_location"):
        FrameMarker("f").location = (1, 0, 0)
    with pytest.raises(AttributeError, match=r"setters \[.*'set_frame'"):
        FrameMarker("f").body = None
    with pytest.raises(AttributeError, match="RigidBody has no attribute"):
        RigidBody("b").inertia_tensor = np.eye(3)
    with pytest.raises(AttributeError, match="did you mean 'gravity'"):
        MechModel("m").gravty = (0, 0, 0)
    muscle.activation_dynamics = True       # a property of the component itself
    muscle.name = "renamed"
    assert muscle.activation_dynamics and muscle.name == "renamed"


def test_controllers_check_names_too():
    controller = make_controller("inverse", "demo", 0.01)
    with pytest.raises(AttributeError, match="did you mean 'h'|InverseForceController has no"):
        controller.step_size = 0.02


def test_subclasses_may_declare_attributes_in_their_methods():
    class Hinge(RigidBody):
        def __init__(self, name):
            super().__init__(name)
            self.axis = np.array([0.0, 0.0, 1.0])

        def set_limit(self, value):
            self.limit = value      # a new name, created by the object's own method

    hinge = Hinge("h")
    hinge.set_limit(1.0)
    hinge.axis = np.array([1.0, 0.0, 0.0])  # existing names are settable from outside
    assert hinge.limit == 1.0 and hinge.axis[0] == 1.0
    with pytest.raises(AttributeError, match="did you mean 'limit'"):
        hinge.limt = 2.0


def test_copies_keep_working():
    m = sm.Millard2012AxialMuscle()
    m.fibre_damping = 0.1
    duplicate = m.copy()
    assert duplicate == m and duplicate is not m
    with pytest.raises(AttributeError):
        duplicate.fiber_damping = 0.2


def test_package_code_may_record_attributes_on_other_objects():
    namespace = {"__name__": "symmuscle.model.example_joint"}
    exec("def attach(body, joint):\n    body.parent_joint = joint\n", namespace)
    body = RigidBody("b")
    namespace["attach"](body, "hinge")          # e.g. a joint recording itself on a body
    assert body.parent_joint == "hinge"
    with pytest.raises(AttributeError, match="did you mean 'parent_joint'"):
        body.parent_jont = "slider"             # user code is still checked


def test_the_opensim_name_table_agrees_with_the_model_file_importer():
    from symmuscle.opensim_io.mapping import SUPPORTED_CLASSES

    for material_class, mappings in SUPPORTED_CLASSES.values():
        if not isinstance(material_class, type):   # a factory of the OpenSim variant
            material_class = type(material_class())
        for mapping in mappings:
            if mapping.symmuscle is None or "/" in mapping.opensim:
                continue   # unmapped, or a property of a curve object (not a muscle attribute)
            assert OPENSIM_NAMES.get(mapping.opensim, mapping.opensim) == mapping.symmuscle, \
                mapping.opensim
            assert mapping.symmuscle in material_class.property_descriptors()

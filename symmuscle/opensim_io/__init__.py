"""Import muscles from OpenSim model files (``.osim`` XML), without OpenSim.

:func:`read_osim_muscles` reads every ``Millard2012EquilibriumMuscle``,
``Thelen2003Muscle`` and ``DeGrooteFregly2016Muscle`` in a model's ForceSet
and builds the matching symmuscle material (``Millard2012AxialMuscle``,
``Thelen2003AxialMuscle``, ``DeGrooteFregly2016AxialMuscle``) from its
properties; :func:`muscle_from_osim` wraps one in a
:class:`symmuscle.model.Muscle`.  Only the standard library XML parser and
NumPy are used: OpenSim is never imported (its Python package bundles its own
CasADi and cannot share a process with symmuscle)::

    import symmuscle as sm
    from symmuscle.opensim_io import muscle_from_osim, read_osim_muscles

    muscles = read_osim_muscles("tests/data/osim/thelen_degroote.osim")
    for m in muscles:                 # name, class, material, path, what was ignored
        print(m.name, m.opensim_class, m.material.max_iso_force, m.ignored)

    (thelen,) = read_osim_muscles("tests/data/osim/thelen_degroote.osim", names=["thelen"])
    (_, origin), (_, insertion) = thelen.path_points      # (frame name, xyz) each
    model = sm.MechModel("imported")
    fixed = model.add_particle(sm.Particle("origin", 1.0, *origin))   # on ground
    fixed.set_dynamic(False)
    # the insertion is given in the slider body's frame, at x = 0.05 in that model
    mass = model.add_particle(sm.Particle("mass", 1.0, insertion[0] + 0.05, *insertion[1:]))
    model.attach_axial_spring(fixed, mass, muscle_from_osim(thelen))
    result = sm.simulate(model, 0.05, h=0.005)

Property mapping (OpenSim -> symmuscle material):

======================================  ==========================================
all three classes                       ``max_isometric_force`` -> ``max_iso_force``,
                                        ``optimal_fiber_length`` -> ``opt_fibre_length``,
                                        ``tendon_slack_length``,
                                        ``pennation_angle_at_optimal`` -> ``opt_pennation_angle``,
                                        ``max_contraction_velocity``,
                                        ``ignore_tendon_compliance`` -> ``rigid_tendon``
Millard2012, DeGrooteFregly2016         ``fiber_damping`` -> ``fibre_damping``
Millard2012, Thelen2003                 ``minimum_activation``,
                                        ``maximum_pennation_angle``; the material
                                        is built with ``curves="opensim"``
Millard2012 curve objects               ``ActiveForceLengthCurve/P`` ->
                                        ``active_P`` (``fiber`` -> ``fibre`` in P),
                                        ``FiberForceLengthCurve/P`` -> ``passive_P``,
                                        ``TendonForceLengthCurve/P`` -> ``tendon_P``,
                                        ``ForceVelocityCurve/P`` -> ``fv_P``
                                        (``max_eccentric_velocity_force_multiplier``
                                        -> ``fv_max_eccentric_force_multiplier``);
                                        an empty optional property is unset
Thelen2003                              ``FmaxTendonStrain``, ``FmaxMuscleStrain``,
                                        ``KshapeActive``, ``KshapePassive``, ``Af``,
                                        ``Flen``, ``fv_linear_extrap_threshold`` ->
                                        ``fmax_tendon_strain``, ``fmax_muscle_strain``,
                                        ``k_shape_active``, ``k_shape_passive``,
                                        ``af``, ``flen``, ``fv_linear_extrap_threshold``
DeGrooteFregly2016                      ``tendon_strain_at_one_norm_force``,
                                        ``passive_fiber_strain_at_one_norm_force`` ->
                                        ``passive_fibre_strain_at_one_norm_force``,
                                        ``active_force_width_scale``,
                                        ``activation_time_constant``,
                                        ``deactivation_time_constant``,
                                        ``activation_dynamics_smoothing``,
                                        ``ignore_passive_fiber_force`` ->
                                        ``ignore_passive_fibre_force``,
                                        ``tendon_compliance_dynamics_mode``
                                        (``implicit`` -> ``tendon_force_state`` True)
======================================  ==========================================

A property missing from a muscle's element takes the value of the file's
``<defaults>`` object of that class when there is one (a curve object only
if the muscle has no element for that curve), as OpenSim does, and else
**OpenSim 4.6's default** (the values
in :data:`OPENSIM_DEFAULTS`, read from OpenSim 4.6 by instantiating each class),
not ArtiSynth's: a Millard muscle without ``fiber_damping`` gets 0.1 (ArtiSynth:
0), a Thelen muscle without ``fv_linear_extrap_threshold`` gets 0.95
(ArtiSynth: 0.99).  Every value written in the file is imported as written.

Millard2012 and Thelen2003 muscles are OpenSim's own (``curves="opensim"``):
Millard's quintic Bezier curves built from the file's curve objects
(customised ones included), OpenSim's damped/undamped adaptation of them
(``fiber_damping`` below 0.001 is OpenSim's undamped model), Thelen's
force-velocity with beta from 2 + 2/Af, the activation floor
``minimum_activation``, the pennation limit ``maximum_pennation_angle`` and
the minimum fibre length they imply.  Their static equilibria match
``equilibrateMuscles`` to OpenSim's own tolerance (1e-8 Fo).
:func:`muscle_from_osim` gives them OpenSim's activation dynamics as the file
has them (``ignore_activation_dynamics``, the time constants).

Whole models: :func:`read_osim_model`; their measured loads (ground reaction
forces of an ``ExternalLoads`` file): :func:`read_external_loads`
(:mod:`symmuscle.opensim_io.external_loads`).

Deliberate differences (what the imported material does not reproduce):

* ``min_control`` / ``max_control``, ``default_activation``,
  ``default_fiber_length``: listed in :attr:`OsimMuscle.ignored`.
* With ``ignore_activation_dynamics`` true, OpenSim floors the activation at
  its activation model's 0.01; the material floors it at ``minimum_activation``.
* ``tendon_compliance_dynamics_mode`` ``explicit`` gives a muscle-length state
  in a symmuscle model (the equilibrium residual is the same).
* The path: plain ``PathPoint`` elements are read; ``ConditionalPathPoint``,
  ``MovingPathPoint``, wrap objects (``PathWrap``) and non-GeometryPath paths
  are reported in :attr:`OsimMuscle.unsupported_path` (or raise with
  ``strict=True``).  A ``ForceSet`` in a separate file (``file=`` attribute) is
  not followed.
"""

from .defaults import OPENSIM_DEFAULTS
from .external_loads import read_external_loads
from .functions import read_function
from .mapping import SUPPORTED_CLASSES
from .model_reader import OsimFrame, OsimFrames, OsimModelInfo, Unsupported, read_osim_model
from .replace_muscles import replace_muscles
from .reader import (OsimImportWarning, OsimMuscle, OsimPathPoint, muscle_from_osim,
                     read_osim_muscles)
from .storage import StorageTable, read_storage, write_storage
from .trajectory import (opensim_paths, read_tracking_reference, symmuscle_names,
                         write_simulation_sto, write_solution_sto)
from .xml import XmlReadError, parse_xml

__all__ = ["OsimMuscle", "OsimPathPoint", "OsimImportWarning", "read_osim_muscles",
           "muscle_from_osim", "SUPPORTED_CLASSES", "OPENSIM_DEFAULTS",
           "StorageTable", "read_storage", "write_storage", "opensim_paths", "symmuscle_names",
           "write_simulation_sto", "write_solution_sto", "read_tracking_reference",
           "XmlReadError", "parse_xml", "read_osim_model", "read_function", "OsimFrame",
           "OsimFrames", "OsimModelInfo", "Unsupported", "replace_muscles",
           "read_external_loads"]

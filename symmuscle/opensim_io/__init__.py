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
    result = sm.simulate(model, 0.05, h=0.01)

Property mapping (OpenSim -> symmuscle material):

======================================  ==========================================
all three classes                       ``max_isometric_force`` -> ``max_iso_force``,
                                        ``optimal_fiber_length`` -> ``opt_fibre_length``,
                                        ``tendon_slack_length``,
                                        ``pennation_angle_at_optimal`` -> ``opt_pennation_angle``,
                                        ``max_contraction_velocity``,
                                        ``ignore_tendon_compliance`` -> ``rigid_tendon``
Millard2012, DeGrooteFregly2016         ``fiber_damping`` -> ``fibre_damping``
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

A property missing from the file takes **OpenSim 4.6's default** (the values
in :data:`OPENSIM_DEFAULTS`, read from OpenSim 4.6 by instantiating each class),
not ArtiSynth's: a Millard muscle without ``fiber_damping`` gets 0.1 (ArtiSynth:
0), a Thelen muscle without ``fv_linear_extrap_threshold`` gets 0.95
(ArtiSynth: 0.99).  Every value written in the file is imported as written.

Deliberate differences (what the imported material does not reproduce):

* ``minimum_activation`` (0.01 by default in Millard and Thelen),
  ``maximum_pennation_angle`` (acos(0.1)), the minimum fibre length they imply,
  ``min_control`` / ``max_control``, ``default_activation``,
  ``default_fiber_length``: ArtiSynth's materials have no activation floor and
  no pennation clamp.  Written in the file, they are listed in
  :attr:`OsimMuscle.ignored`.
* Millard2012 curves: ArtiSynth's materials use fixed cubic Hermite
  approximations of OpenSim's *default* quintic Bezier curves (they differ by
  up to 0.094).  A curve object customised in the file (any property other
  than OpenSim's defaults) cannot be represented: it is listed in
  ``ignored`` and a :class:`OsimImportWarning` is issued.  The values OpenSim
  writes itself when it adapts the curves to the damped or undamped model
  (active force-length ``minimum_value`` 0 or 0.1, force-velocity slopes at
  +-vmax 0 or half the slopes near vmax) count as default.
* Millard2012 ``fiber_damping``: OpenSim treats a value below 0.001 as 0 (its
  undamped model, with an active floor of 0.1); the imported value is the
  file's.
* Thelen2003 force-velocity: ArtiSynth's curve (and so the imported
  material) differs from OpenSim's in the eccentric ``beta``; the static
  (zero-velocity) equilibria agree.
* Activation dynamics: only the DeGrooteFregly2016 law is symmuscle's (see
  :func:`muscle_from_osim`).  Millard's and Thelen's activation models and
  time constants are listed in ``ignored``.
* ``tendon_compliance_dynamics_mode`` ``explicit`` gives a muscle-length state
  in a symmuscle model (the equilibrium residual is the same).
* The path: plain ``PathPoint`` elements are read; ``ConditionalPathPoint``,
  ``MovingPathPoint``, wrap objects (``PathWrap``) and non-GeometryPath paths
  are reported in :attr:`OsimMuscle.unsupported_path` (or raise with
  ``strict=True``).  A ``ForceSet`` in a separate file (``file=`` attribute) is
  not followed.
"""

from .defaults import OPENSIM_DEFAULTS
from .mapping import SUPPORTED_CLASSES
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
           "XmlReadError", "parse_xml"]

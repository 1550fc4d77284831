"""Muscle redundancy with prescribed kinematics (what Moco's MocoInverse
solves), built on numbers of the model along the motion:

    from ocp.inverse import MuscleRedundancyProblem
    problem = MuscleRedundancyProblem(model, "motion.sto", reserves=2.0,
                                      mesh_interval=0.05, tolerance=1e-4)
    solution = problem.solve()
    print(solution.summary()); solution.write_sto("inverse_solution.sto")

Measured loads (ground reaction forces): ``external_loads="grf.xml"``.
"""

from .kinematics import PrescribedKinematics, QuinticSpline, lowpass_filter
from .mechanics import MotionMechanics, motion_mechanics
from .problem import MuscleRedundancyProblem, add_external_loads, reserve_name
from .solution import InverseSolution

__all__ = ["MuscleRedundancyProblem", "InverseSolution", "PrescribedKinematics",
           "QuinticSpline", "lowpass_filter", "MotionMechanics", "motion_mechanics",
           "reserve_name", "add_external_loads"]

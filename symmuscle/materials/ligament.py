"""Blankevoort1991AxialLigament (manual 4.5.5.3)."""

from __future__ import annotations

import casadi as ca

from ..evaluation import Value
from .base import AxialMaterial
from .properties import Property, Range


class Blankevoort1991AxialLigament(AxialMaterial):
    """Manual eqs. (4.20)-(4.21): with strain e = (l - l0)/l0 and
    edot = ldot/l0, F = fe(e) + fd(edot) where fe is 0 for e < 0,
    k e^2/(2 et) up to et and k (e - et/2) beyond, and fd = d edot while the
    ligament is stretched and lengthening (else 0).

    ``Blankevoort1991AxialLigament(stiffness=100, slack_length=0, damping=0.003)``;
    ``slack_length`` (l0) must be set to a positive value before evaluation.
    """

    linear_stiffness = Property(100.0, "stiffness k of the linear region", Range(0.0))
    transition_strain = Property(0.06, "strain et where the toe region ends",
                                 Range(0.0, low_open=True))
    damping = Property(0.003, "damping d on the strain rate", Range(0.0))
    slack_length = Property(0.0, "slack length l0", Range(0.0))

    def __init__(self, stiffness=100.0, slack_length=0.0, damping=0.003):
        super().__init__()
        self.set_properties(linear_stiffness=stiffness, slack_length=slack_length,
                            damping=damping)

    def check_properties(self) -> None:
        self.require_positive("slack_length", "to evaluate the ligament")

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        slack, k, et = self.slack_length, self.linear_stiffness, self.transition_strain
        strain = (l - slack) / slack
        strain_rate = ldot / slack
        elastic = ca.if_else(strain < 0, 0,
                             ca.if_else(strain <= et, k * (strain * strain / (2 * et)),
                                        k * (strain - et / 2)))
        stretching = ca.logic_and(strain > 0, strain_rate > 0)
        return elastic + ca.if_else(stretching, self.damping * strain_rate, 0)

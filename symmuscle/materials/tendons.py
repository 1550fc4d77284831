"""Tendon materials (manual 4.5.5.1-4.5.5.2): F = Fo fT(l / T), the whole
spring being the tendon."""

from __future__ import annotations

from ..curves import millard2012, thelen2003
from ..evaluation import Value
from .base import AxialMaterial
from .properties import Property, Range


class TendonMaterial(AxialMaterial):
    """Shared properties of the tendon materials."""

    max_iso_force = Property(1000.0, "maximum isometric force Fo", Range(0.0))
    tendon_slack_length = Property(0.2, "tendon slack length T", Range(0.0, low_open=True))

    def __init__(self, fmax=1000.0, tslack=0.2):
        super().__init__()
        self.set_properties(max_iso_force=fmax, tendon_slack_length=tslack)

    def tendon_force_length(self, ltn: Value) -> Value:
        raise NotImplementedError

    def force(self, l: Value, ldot: Value, l0: Value, excitation: Value) -> Value:
        return self.max_iso_force * self.tendon_force_length(l / self.tendon_slack_length)


class Millard2012AxialTendon(TendonMaterial):
    """Manual eq. (4.18) with the Millard2012 tendon curve.
    ``Millard2012AxialTendon(fmax=1000, tslack=0.2)``."""

    def tendon_force_length(self, ltn: Value) -> Value:
        return millard2012.tendon_force_length(ltn)


class Thelen2003AxialTendon(TendonMaterial):
    """Manual eq. (4.19) with the Thelen2003 tendon curve.
    ``Thelen2003AxialTendon(fmax=1000, tslack=0.2)``."""

    fmax_tendon_strain = Property(0.04, "tendon strain at maximum isometric force e0T",
                                  Range(0.0, low_open=True))

    def tendon_force_length(self, ltn: Value) -> Value:
        return thelen2003.tendon_force_length(ltn, self.fmax_tendon_strain)

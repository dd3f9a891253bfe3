"""Adapter between the plant's fingertip F/T sensors and the slip controllers of 000
(`controllers.slippage`, `controllers.friction_estimation`, `controllers.slip_reflex`).

The ThimbleSense-like readings of :class:`sim.sensors.FTReading` already carry the contact
quantities of intrinsic contact sensing (normal force, tangential force, torsion about the
contact normal at the contact centroid); this module hands them to the controllers as
:class:`controllers.slippage.TipContact` and builds the :class:`SlipFrame` the reflex
controller reads (every ``ControlFrame`` carries ``tip_contact`` now: ``slip_frame`` is
``sim.adapters.control_frame``). The model's own friction (what the estimate should find) is
read here too, for tests and reports only.
"""

from __future__ import annotations

from collections.abc import Mapping

from controllers.slip_reflex import SlipFrame
from controllers.slippage import TipContact
from sim.adapters import TipContacts, control_frame
from sim.plant import Plant
from sim.sensors import SensorFrame


def tip_contacts(frame: SensorFrame) -> dict[str, TipContact]:
    """||F_n|| [N], ||F_t|| [N] and the torsion tau [Nm] of every F/T fingertip of `frame`
    (0, 0, 0 for a tip out of contact), evaluated now."""
    return dict(TipContacts(frame.ft))


def slip_frame(
    plant: Plant, frame: SensorFrame, emg: Mapping[str, float] | None = None
) -> SlipFrame:
    """The reflex controller's view of one sensor frame: the ordinary control frame
    (``sim.adapters.control_frame``), which carries the fingertip contacts."""
    return control_frame(plant, frame, emg)


def true_friction(plant: Plant) -> tuple[float, float]:
    """(mu_T [-], mu_R [m]) of the object's first geom as MuJoCo uses them against the hand.

    For a hand with a skin (``HandSpec.skin_friction``) the hand-object contacts are explicit
    ``pair`` s whose friction (the larger of the skin's and the surface's,
    ``sim.scene._skin_contacts``) governs: the pair's sliding and spin coefficients. Otherwise
    the object geoms have ``priority`` 1, so their sliding and torsional coefficients govern
    (docs/model.md). Ground truth, never for controllers."""
    m = plant.model
    geom = m.geom("object_g0").id
    for k in range(m.npair):
        if geom in (m.pair_geom1[k], m.pair_geom2[k]):
            return float(m.pair_friction[k][0]), float(m.pair_friction[k][2])
    return float(m.geom_friction[geom][0]), float(m.geom_friction[geom][1])

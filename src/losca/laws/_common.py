"""Parameters shared by the built-in laws' declarations."""

from .. import defaults as D
from ..flight.laws import Param

K = Param(D.GAIN, 1e-6, 100.0, "1/s", "gain k of Eq. (7)")
TAU = Param(0.5, 0.0, 60.0, "s", "time constant of the bearing-rate filter")
POLICY_DOC = "side at activation: fixed, shortest turn, or pass-behind (sign of lambda_dot)"
POLICY = Param("fixed", doc=POLICY_DOC, choices=("fixed", "shortest", "pass-behind"))
SIDE_DOC = "side of the fixed policy (obstacle kept on the left or right)"
SIDE = Param("left", doc=SIDE_DOC, choices=("left", "right"))
BETA = Param(0.7, 0.0, 1.5, "rad", "bias beta: eta_s is driven to -s beta, so the range opens (static obstacle)")
PROTECT = Param(150.0, 1.0, 1e4, "m", "protected radius")
HEADING_GAIN = Param(1.0, 1e-3, 100.0, "1/s", "heading-error gain")
TANGENT_MEMORY = {"side": 0.0, "engaged": 0.0, "stamp": float("-inf"), "bearing": 0.0, "rate": 0.0, "count": 0.0}
"""Memory of the tangent family (:func:`losca.core.laws.tangent_step`)."""


def fixed_side(values: dict) -> bool:
    """The continuous reference integrates a tangent law only with a fixed side."""
    return values.get("policy", "fixed") == "fixed"

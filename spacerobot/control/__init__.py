"""The on-line controllers of Chapter 4 and the interface for laws of one's own.

``tracking``
    The Liapunov-like tracking laws of Sec. 4.1 (original and decoupled).
``vibration``
    The vibration control of Sec. 4.2: disturbance rejection and the LQR system.
``zoh``
    The zero-order hold of the elastic system (Eq. 4.45): matrix exponential and
    discretisation.
``riccati``
    The discrete algebraic Riccati equation (4.47) and the gain (4.48).
``law``
    A law of one's own, for a planar or a spatial robot: :class:`Law`, a function
    ``law(t, meas, params, out)`` writing the inputs u (or Q).
``controller``
    What a planar law of one's own measures (Sec. 4.1.2), and an example.

Every compiled function here works on buffers its caller owns.
"""

from spacerobot.control.controller import measurement_layout, station_keeping, station_keeping_gains
from spacerobot.control.law import Law

__all__ = ["Law", "measurement_layout", "station_keeping", "station_keeping_gains"]

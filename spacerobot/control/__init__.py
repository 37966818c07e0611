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
``controller``
    The plug-in interface ``law(t, meas, params, Q)``.

Every compiled function here works on buffers its caller owns.
"""

from spacerobot.control.controller import measurement_layout, station_keeping, station_keeping_gains

__all__ = ["measurement_layout", "station_keeping", "station_keeping_gains"]

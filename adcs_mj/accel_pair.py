"""The accelerometer pair's angular reading, defined once.

Two tangential accelerometers a distance ``s`` apart on the HDA read accelerations that
differ by the HDA's angular acceleration times ``s``; a common linear acceleration
cancels. ``s`` is the configuration's ``sensor.separation_m`` (the MuJoCo model places
the sites that far apart, :class:`adcs_mj.physics.plant.DrivePlant` checks it). Every
reader of the pair (the ADCS paths, the supervisor, the plant's read-outs, the analog
path's coupling, the identification) calls :func:`angular_acceleration`; the digital
path's per-sample hot path writes the same expression inline.
"""

from __future__ import annotations

__all__ = ["angular_acceleration"]


def angular_acceleration(accel_a_m_s2, accel_b_m_s2, separation_m):
    """The HDA's angular acceleration from the accelerometer pair, rad/s^2.

    Parameters
    ----------
    accel_a_m_s2, accel_b_m_s2 : float or ndarray
        Tangential readings of accelerometers A and B, m/s^2.
    separation_m : float or ndarray
        Distance between them, m (``sensor.separation_m``).

    Returns
    -------
    float or ndarray
        ``(a_A - a_B) / s``, rad/s^2, positive counter-clockwise about +z.

    Examples
    --------
    >>> angular_acceleration(0.05, 0.0, 0.05)
    1.0
    """
    return (accel_a_m_s2 - accel_b_m_s2) / separation_m

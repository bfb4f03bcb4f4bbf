"""The rack against the analytic model of N drives on a cage.

- :func:`rack_modes_check`: the oscillatory modes of MuJoCo's linearised rack (one
  physics step, finite differences at rest) against the eigenvalues of the analytic
  M, B, K (:func:`adcs_mj.physics.rack.rack_matrices`).
- :func:`rack_frf_check`: the frequency response from one drive's coil current to
  another drive's PES (servos open, arm of the victim free), MuJoCo's linearisation
  against the analytic model discretised with the same zero-order hold at ``h``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.linalg import expm

from adcs_mj.config import DriveConfig
from adcs_mj.physics.plant import _transition_fd_rk4
from adcs_mj.physics.rack import (
    RackConfig,
    _transforms,
    build_rack_model,
    rack_matrices,
    rack_modes_analytic,
    rack_to_dict,
)

__all__ = ["rack_linearization", "rack_modes_check", "rack_frf_check", "RACK_TOLERANCES",
           "VALIDATION_RACK", "validate_rack"]

#: Tolerances of ``validate``'s rack checks: mode frequency and damping ratio
#: (relative), FRF magnitude (dB) and phase (degrees) over 10-1000 Hz.
RACK_TOLERANCES = {"mode_rel": 0.005, "frf_db": 0.5, "frf_deg": 3.0}

#: The rack ``adcs-mj validate`` checks: 3 drives offset in x and y, one raised, turned
#: 0, 30 and -90 degrees, so every cross term of the cage coupling is exercised (12
#: modes; both checks take about 0.05 s).
VALIDATION_RACK = RackConfig(drives=3, positions_m=((-0.16, 0.02, 0.0), (0.0, 0.0, 0.09),
                                                    (0.16, -0.01, 0.0)),
                             angles_deg=(0.0, 30.0, -90.0))


def rack_linearization(rack: RackConfig, cfg) -> tuple:
    """``(A, B, RackModel)``: one physics step of the rack, linearised at rest.

    ``x = [dq, qvel]``, ``u = ctrl`` (every drive's coil current, A).
    """
    rm = build_rack_model(rack, cfg)
    m = rm.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    nx = 2 * m.nv
    A, B = np.zeros((nx, nx)), np.zeros((nx, m.nu))
    C, D = np.zeros((m.nsensordata, nx)), np.zeros((m.nsensordata, m.nu))
    if m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:
        _transition_fd_rk4(m, d, 1e-6, True, A, B, C, D)
    else:
        mujoco.mjd_transitionFD(m, d, 1e-6, True, A, B, C, D)
    return A, B, rm


def _analytic_cfgs(rm, analytic_cfg):
    """The drives of the analytic reference: MuJoCo's, or ``analytic_cfg`` for every one."""
    if analytic_cfg is None:
        return list(rm.cfgs)
    if isinstance(analytic_cfg, DriveConfig):
        return [analytic_cfg] * len(rm.cfgs)
    return list(analytic_cfg)


def rack_modes_check(rack: RackConfig, cfg: DriveConfig, *, min_freq_hz: float = 1.0,
                     analytic_cfg=None) -> list:
    """MuJoCo's rack modes against the analytic ones, paired in order of |s|.

    ``analytic_cfg`` (a drive, or one per drive; default ``cfg``) is the analytic
    reference's drive: another drive shows that the check can fail.

    Returns
    -------
    list of dict
        ``mujoco_hz``, ``analytic_hz`` (natural frequencies), ``mujoco_zeta``,
        ``analytic_zeta``, ``freq_error`` (relative), ``zeta_error`` (relative).

    Raises
    ------
    AssertionError
        If the two models have a different number of oscillatory modes.
    """
    A, _, rm = rack_linearization(rack, cfg)
    h = rm.model.opt.timestep
    s = np.log(np.linalg.eigvals(A).astype(complex)) / h
    s = s[(s.imag > 0) & (np.abs(s) >= 2 * math.pi * min_freq_hz)]
    s = s[np.argsort(np.abs(s))]
    sa = rack_modes_analytic(rack, _analytic_cfgs(rm, analytic_cfg))
    if len(s) != len(sa):
        raise AssertionError(f"MuJoCo has {len(s)} oscillatory modes, the analytic rack "
                             f"{len(sa)}")
    rows = []
    for a, b in zip(s, sa, strict=True):
        za, zb = -a.real / abs(a), -b.real / abs(b)
        rows.append({"mujoco_hz": abs(a) / (2 * math.pi), "analytic_hz": abs(b) / (2 * math.pi),
                     "mujoco_zeta": za, "analytic_zeta": zb,
                     "freq_error": abs(abs(a) / abs(b) - 1), "zeta_error": abs(za / zb - 1)})
    return rows


def _analytic_coil_to_pes(rack: RackConfig, cfgs, source: int, victim: int, h: float,
                          freqs_hz: np.ndarray) -> np.ndarray:
    """Analytic FRF coil current of ``source`` -> PES of ``victim`` (tracks/A), ZOH at h.

    The coil's reaction ``-K_t i`` acts on the source's HDA body: generalised forces
    ``-K_t i Tc^T e3`` on the cage and ``-K_t i e3`` on its own HDA coordinates. The
    victim's unpowered balanced arm keeps its inertial angle, so its PES is
    ``-K_tpd (theta_c + theta_victim)``.
    """
    M, Bm, K, names = rack_matrices(rack, cfgs)
    n = len(M)
    cage = rack.cage == "compliant"
    q = np.zeros(n)
    tc, _ = _transforms(rack, source)
    kt = cfgs[source].actuator.torque_constant_n_m_per_a
    if cage:
        q[:3] -= kt * tc.T @ np.array([0.0, 0.0, 1.0])
    if f"d{source}_hda_theta" in names:
        q[names.index(f"d{source}_hda_theta")] -= kt
    c = np.zeros(n)
    if cage:
        c[2] = -1.0
    if f"d{victim}_hda_theta" in names:
        c[names.index(f"d{victim}_hda_theta")] = -1.0
    c *= cfgs[victim].servo.tracks_per_rad
    minv = np.linalg.inv(M)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ Bm]])
    b = np.concatenate([np.zeros(n), minv @ q])
    # zero-order hold at h: the exponential of the augmented matrix
    big = np.zeros((2 * n + 1, 2 * n + 1))
    big[:2 * n, :2 * n], big[:2 * n, 2 * n] = a * h, b * h
    e = expm(big)
    ad, bd = e[:2 * n, :2 * n], e[:2 * n, 2 * n]
    cd = np.concatenate([c, np.zeros(n)])
    z = np.exp(1j * 2 * math.pi * freqs_hz * h)
    eye = np.eye(2 * n)
    return np.array([cd @ np.linalg.solve(zk * eye - ad, bd) for zk in z])


def rack_frf_check(rack: RackConfig, cfg, *, source: int = 1, victim: int = 0,
                   freqs_hz=None, analytic_cfg=None) -> dict:
    """FRF from drive ``source``'s coil current to drive ``victim``'s PES, both models.

    Parameters
    ----------
    rack : RackConfig
        A compliant cage (with a rigid one the drives do not couple).
    cfg : DriveConfig or sequence
    source, victim : int
        Distinct drive indices.
    freqs_hz : array, optional
        Default 40 log-spaced points over 10-1000 Hz.
    analytic_cfg : DriveConfig or sequence, optional
        The analytic reference's drive(s) (default: MuJoCo's).

    Returns
    -------
    dict
        ``freqs_hz``, ``mujoco`` and ``analytic`` (complex, tracks/A),
        ``max_db_error``, ``max_deg_error``, ``peak_tracks_per_a`` and ``peak_hz`` (the
        true peak of the MuJoCo FRF over the band, not the largest grid value, which is
        ``grid_max_tracks_per_a``).
    """
    if source == victim:
        raise ValueError(f"source and victim must differ, got {source} for both")
    f = np.geomspace(10.0, 1000.0, 40) if freqs_hz is None else np.asarray(freqs_hz, float)
    A, B, rm = rack_linearization(rack, cfg)
    m = rm.model
    h = m.opt.timestep
    c = np.zeros(2 * m.nv)
    c[rm.arm_dof_adr[victim]] = rm.cfgs[victim].servo.tracks_per_rad
    bj = B[:, rm.vcm_ctrl_adr[source]]
    z = np.exp(1j * 2 * math.pi * f * h)
    eye = np.eye(2 * m.nv)
    def response(freq):
        return c @ np.linalg.solve(np.exp(1j * 2 * math.pi * freq * h) * eye - A, bj)

    hm = np.array([c @ np.linalg.solve(zk * eye - A, bj) for zk in z])
    ha = _analytic_coil_to_pes(rack, _analytic_cfgs(rm, analytic_cfg), source, victim, h, f)
    db = 20 * np.log10(np.abs(hm) / np.abs(ha))
    deg = np.degrees(np.angle(hm / ha))
    peak_hz, peak = _true_peak(response, A, h, f)
    return {"freqs_hz": f, "mujoco": hm, "analytic": ha,
            "max_db_error": float(np.max(np.abs(db))),
            "max_deg_error": float(np.max(np.abs(deg))),
            "peak_tracks_per_a": peak, "peak_hz": peak_hz,
            "grid_max_tracks_per_a": float(np.max(np.abs(hm)))}


def _true_peak(response, A, h: float, f) -> tuple[float, float]:
    """The largest ``|response|`` over ``[f.min(), f.max()]`` Hz, and where it is.

    A 40-point grid misses a lightly damped resonance between its points (the rack's
    0.982 tracks/A on the grid against a 1.03 peak). Candidates: every grid point and
    the damped frequency of every pole of the sampled model ``A`` (``z = e^{s h}``) in
    the band; each is refined by a bounded search between its neighbours.
    """
    from scipy.optimize import minimize_scalar

    lo, hi = float(np.min(f)), float(np.max(f))
    poles = np.linalg.eigvals(A)
    wd = np.abs(np.angle(poles[np.abs(poles) > 0])) / (2 * math.pi * h)
    cands = np.unique(np.concatenate([np.asarray(f, float), wd[(wd > lo) & (wd < hi)]]))
    best_f, best = lo, -1.0
    for fc in cands:
        a, b = max(lo, fc * 0.97), min(hi, fc * 1.03)
        if b > a:
            r = minimize_scalar(lambda x: -abs(response(x)), bounds=(a, b), method="bounded",
                                options={"xatol": 1e-6 * fc})
            fx, val = float(r.x), float(-r.fun)
        else:
            fx, val = float(fc), float(abs(response(fc)))
        if val > best:
            best_f, best = fx, val
    return best_f, best


def validate_rack(rack: RackConfig, cfg, *, analytic_cfg=None,
                  tolerances: dict | None = None) -> dict:
    """Both rack checks with their pass flags (the rack part of ``validate``).

    Parameters
    ----------
    rack : RackConfig
    cfg : DriveConfig or sequence
        The drive(s). A flexible HDA is checked as rigid: the analytic rack
        (:func:`~adcs_mj.physics.rack.rack_matrices`) has the mount modes only, and the
        record says so (``hda_flexible_ignored``).
    analytic_cfg : DriveConfig or sequence, optional
        The analytic reference's drive(s) (default ``cfg``).
    tolerances : dict, optional
        ``mode_rel``, ``frf_db``, ``frf_deg`` (default :data:`RACK_TOLERANCES`).

    Returns
    -------
    dict
        ``rack`` (drives, positions, angles, cage, HDA mounting), ``modes`` (rows, each
        with ``pass``), ``modes_pass``, ``frf`` (``source``, ``victim``, ``freqs_hz``
        range, ``n_freqs``, ``max_db_error``, ``max_deg_error``, ``peak_tracks_per_a``
        with its ``peak_hz`` (the true peak), ``grid_max_tracks_per_a``,
        ``pass``; ``None`` when the drives do not couple: rigid cage or one drive),
        ``frf_pass``, ``tolerances``, ``hda_flexible_ignored``, ``pass``.
    """
    cfgs = [cfg] * rack.drives if isinstance(cfg, DriveConfig) else list(cfg)
    acfg = analytic_cfg
    flex = any(c.hda.flexible.enabled for c in cfgs)
    if flex:
        from adcs_mj.config import with_overrides

        rigid = {"hda.flexible.enabled": False}
        cfgs = [with_overrides(c, rigid) if c.hda.flexible.enabled else c for c in cfgs]
        if acfg is not None:
            acfg = [acfg] * rack.drives if isinstance(acfg, DriveConfig) else list(acfg)
            acfg = [with_overrides(c, rigid) if c.hda.flexible.enabled else c for c in acfg]
    rows = rack_modes_check(rack, cfgs, analytic_cfg=acfg)
    tol = dict(RACK_TOLERANCES if tolerances is None else tolerances)
    for r in rows:
        r["pass"] = bool(r["freq_error"] < tol["mode_rel"] and r["zeta_error"] < tol["mode_rel"])
    modes_ok = all(r["pass"] for r in rows)
    out = {"rack": rack_to_dict(rack),
           "modes": rows, "modes_pass": modes_ok, "tolerances": dict(tol),
           "hda_flexible_ignored": flex}
    if rack.cage == "compliant" and rack.drives >= 2:
        frf = rack_frf_check(rack, cfgs, analytic_cfg=acfg)
        ok = bool(frf["max_db_error"] < tol["frf_db"] and frf["max_deg_error"] < tol["frf_deg"])
        out["frf"] = {"source": 1, "victim": 0, "freqs_hz": [10.0, 1000.0],
                      "n_freqs": len(frf["freqs_hz"]),
                      "max_db_error": frf["max_db_error"],
                      "max_deg_error": frf["max_deg_error"],
                      "peak_tracks_per_a": frf["peak_tracks_per_a"],
                      "peak_hz": frf["peak_hz"],
                      "grid_max_tracks_per_a": frf["grid_max_tracks_per_a"], "pass": ok}
        out["frf_pass"] = ok
    else:
        out["frf"], out["frf_pass"] = None, True
    out["pass"] = bool(modes_ok and out["frf_pass"])
    return out

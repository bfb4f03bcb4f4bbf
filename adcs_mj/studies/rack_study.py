"""The report's rack of drives: the idle victim's PES and the neighbours' throughput
against the number of drives and the cage's stiffness, without and with ADCS.

Every point is one rack run (:func:`adcs_mj.simulation.rack.run_rack`) of the
``idle-victim`` workload: drive 0 track-follows while the others serve queued seek
requests (``docs/rack.md``). The same seed gives drive i the same request stream at
every N and every cage, so the points differ only in what is varied.
"""

from __future__ import annotations

from dataclasses import replace

from adcs_mj.config import DriveConfig
from adcs_mj.physics.rack import RackConfig
from adcs_mj.simulation.rack import rack_metrics, run_rack, workload_targets

__all__ = ["rack_scaling", "RACK_STUDY_DRIVES", "RACK_STUDY_CAGE_HZ", "RACK_STUDY_SETTINGS"]

#: Numbers of drives (full, quick setting).
RACK_STUDY_DRIVES = {False: (1, 2, 4, 8), True: (1, 2, 4)}
#: Cage rotation mount frequencies, Hz (drives held rigid), at N = 4 (full, quick).
RACK_STUDY_CAGE_HZ = {False: (25.0, 50.0, 100.0, 200.0), True: (25.0, 100.0)}
#: The workload: requests per neighbour (Hz), seek lengths up to (tracks), run length
#: (s; full, quick).
RACK_STUDY_SETTINGS = {"seek_rate_hz": 100.0, "max_tracks": 1000,
                       "duration_s": {False: 0.2, True: 0.05}}


def _point(cfg, rack, duration_s, seed, gain) -> dict:
    s = RACK_STUDY_SETTINGS
    sched = workload_targets("idle-victim", rack.drives, seek_rate_hz=s["seek_rate_hz"],
                             max_tracks=s["max_tracks"], duration_s=duration_s,
                             sample_rate_hz=cfg.servo.sample_rate_hz, seed=seed, victim=0)
    res = run_rack(cfg, rack, duration_s=duration_s, targets=sched, gain=gain, seed=seed,
                   signals="all")
    ms = [rack_metrics(r, q) for r, q in zip(res, sched, strict=True)]
    lat = [m["mean_latency_s"] for m in ms[1:] if m["mean_latency_s"] is not None]
    return {"victim_pes_sigma_tracks": ms[0]["pes_sigma_tracks"],
            "victim_pes_3sigma_tracks": ms[0]["pes_3sigma_tracks"],
            "seeks_requested": sum(m["seeks_commanded"] for m in ms),
            "seeks_completed": sum(m["seeks_completed"] for m in ms),
            "mean_latency_s": sum(lat) / len(lat) if lat else None,
            "cage_angacc_peak_rad_s2": max(m.get("cage_angacc_peak_rad_s2", 0.0) for m in ms)}


def rack_scaling(cfg: DriveConfig, *, quick: bool = False, seed: int = 0) -> dict:
    """Victim PES sigma and throughput against N and against the cage's stiffness.

    Parameters
    ----------
    cfg : DriveConfig
        Every drive.
    quick : bool
        Fewer points and 0.05 s runs (instead of 0.2 s).
    seed : int
        The requests' and the sensors' seed.

    Returns
    -------
    dict
        ``drives`` (N values), ``by_drives`` and ``by_cage`` (per point ``without`` and
        ``with``: ``victim_pes_sigma_tracks``, ``victim_pes_3sigma_tracks``,
        ``seeks_requested``, ``seeks_completed``, ``mean_latency_s`` (neighbours'),
        ``cage_angacc_peak_rad_s2``), ``cage_rotation_hz`` (at N = 4), ``duration_s``,
        ``seek_rate_hz``, ``max_tracks``, ``seed``, ``gain_with`` (L_opt).
    """
    dur = RACK_STUDY_SETTINGS["duration_s"][bool(quick)]

    def both(rack):
        out = {}
        for name, g in (("without", 0.0), ("with", "opt")):
            out[name] = _point(cfg, rack, dur, seed, g)
        return out

    ns = RACK_STUDY_DRIVES[bool(quick)]
    by_n = [dict(drives=n, **both(RackConfig(drives=n))) for n in ns]
    base = RackConfig(drives=4)
    hz = RACK_STUDY_CAGE_HZ[bool(quick)]
    by_cage = [dict(rotation_freq_hz=f, **both(replace(base, rotation_freq_hz=f))) for f in hz]
    return {"drives": list(ns), "by_drives": by_n, "cage_rotation_hz": list(hz),
            "by_cage": by_cage, "duration_s": dur, "workload": "idle-victim",
            "seek_rate_hz": RACK_STUDY_SETTINGS["seek_rate_hz"],
            "max_tracks": RACK_STUDY_SETTINGS["max_tracks"], "seed": seed,
            "gain_with": cfg.l_opt, "cage_translation_hz": base.translation_freq_hz}

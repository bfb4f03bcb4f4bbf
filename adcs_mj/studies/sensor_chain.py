"""How much compensation survives a real accelerometer pair: the chain, term by term.

For each term of the accelerometer chain (``docs/sensors.md``) at the source's spec
values, alone and all together, the improvement factor of ADCS at ``L_opt`` (the
track error's amplitude at L = 0 over that at L_opt) under sinusoidal frame vibration,
from MuJoCo runs of the batched engine.
"""

from __future__ import annotations

from collections.abc import Sequence

from adcs_mj.config import DriveConfig, with_overrides
from adcs_mj.simulation import scenarios
from adcs_mj.simulation.results import steady_amplitude

__all__ = ["SPEC_TERMS", "chain_configs", "chain_improvements"]

#: Each term of the chain at the sheet's value (``docs/sensors.md``), as config overrides.
SPEC_TERMS = {
    "mismatch 5 %": {"sensor.gain_error_a": 0.025, "sensor.gain_error_b": -0.025},
    "transverse 5 %": {"sensor.transverse_sensitivity": 0.05},
    "AC coupling 0.1 s": {"sensor.discharge_time_s": 0.1},
    "resonance 120 kHz": {"sensor.resonance_hz": 120e3},
    "noise 0.02 g": {"sensor.noise_density_g_rthz": 2e-4},
    "range 1000 g": {"sensor.range_g": 1000.0},
    "ADC 16 bit": {"sensor.adc_bits": 16.0, "sensor.adc_range_g": 1000.0},
    "delay 10 us": {"sensor.delay_s": 1e-5},
}


def chain_configs(cfg: DriveConfig) -> dict[str, DriveConfig]:
    """The ideal drive, each term alone and all terms together.

    Returns
    -------
    dict of str to DriveConfig
        ``"ideal"``, every :data:`SPEC_TERMS` name, and ``"all together"``.
    """
    out = {"ideal": cfg}
    every: dict = {}
    for name, over in SPEC_TERMS.items():
        out[name] = with_overrides(cfg, over)
        every.update(over)
    out["all together"] = with_overrides(cfg, every)
    return out


def chain_improvements(cfg: DriveConfig, cases: Sequence[tuple] = (
        ("x", 20.0), ("x", 80.0), ("x", 150.0), ("y", 80.0), ("random", "rv-enterprise")), *,
        amp_g: float = 0.5, random_s: float = 0.6, seed: int = 0, threads: int | None = None,
        quiet: bool = True) -> dict:
    """ADCS improvement factor for every chain configuration and vibration case.

    Parameters
    ----------
    cfg : DriveConfig
        The drive (its sensor section is the ideal reference).
    cases : sequence of (axis, frequency in Hz) or ("random", profile name)
        Frame vibrations: sinusoidal (``amp_g`` g; default durations), or random with a
        built-in profile (a ``random_s`` record; the factor is then the ratio of the
        PES sigmas).
    amp_g : float
        Amplitude, g.
    random_s : float
        Length of a random record, s (0.1 s of it discarded).
    seed : int
        Seed of the noise streams.
    threads : int, optional
        Rollout threads.
    quiet : bool
        No progress on stderr.

    Returns
    -------
    dict
        ``{"cases": [[axis, hz], ...], "rows": {config name: [factor per case]},
        "l0_tracks": [...], "lopt_tracks": {name: [...]}}``; factor = amplitude at
        L = 0 / amplitude at L_opt, both fitted at the vibration frequency over the
        steady part.
    """
    from adcs_mj.scale.batch import BatchSimulator, World

    configs = chain_configs(cfg)
    worlds, keys = [], []
    from adcs_mj.simulation.random_vibration import random_vibration

    for axis, hz in cases:
        if axis == "random":
            scn = random_vibration(hz, duration_s=random_s, seed=seed,
                                   sample_rate_hz=cfg.servo.sample_rate_hz)
        else:
            scn = scenarios.vibration(axis, hz, amp_g)
        worlds.append(World(cfg, scn, gain=0.0, filter="none", seed=seed))
        keys.append(("L0", axis, hz))
        for name, c in configs.items():
            worlds.append(World(c, scn, gain="opt", filter="none", seed=seed))
            keys.append((name, axis, hz))
    out = BatchSimulator(worlds, threads=threads, signals="metrics", quiet=quiet).run()
    amp: dict = {}
    for key, res, w in zip(keys, out.results, worlds, strict=True):
        t, pes = res.signals["time_s"], res.signals["pes_tracks"]
        keep = t >= w.scenario.steady_from_s
        if key[1] == "random":
            amp[key] = res.metrics["pes_sigma_tracks"]
        else:
            amp[key] = steady_amplitude(t[keep], pes[keep], key[2])
    l0 = [amp[("L0", a, h)] for a, h in cases]
    rows = {name: [amp[("L0", a, h)] / amp[(name, a, h)] for a, h in cases]
            for name in configs}
    return {"cases": [[a, h if a == "random" else float(h)] for a, h in cases], "rows": rows,
            "l0_tracks": l0,
            "lopt_tracks": {name: [amp[(name, a, h)] for a, h in cases] for name in configs},
            "amp_g": amp_g, "terms": {k: dict(v) for k, v in SPEC_TERMS.items()}}

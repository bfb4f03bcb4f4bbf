"""A rack run: N drives in one MuJoCo world, every servo driven by the one run kernel.

:class:`RackStepper` is a stepper of :class:`~adcs_mj.simulation.engine.Engine`: its
``measure``/``command``/``advance`` read and write the N drives' addresses in one
``MjData``, with the readings of ``mj_forward`` at the sample instant as for one drive
(``docs/timing.md``). Each drive's logs are gathered into the layout of the
single-drive mounted model (frame joints = the cage's pose; zeros when the cage or the
HDA mounts are rigid), so the engine's checks and signals apply per drive unchanged.

Workloads (:func:`workload_targets`) are per-drive request streams: seek requests
arrive as a Poisson process at ``seek_rate_hz``, lengths uniform in 1..``max_tracks``
with a random direction, each drive from its own seeded stream. Each drive serves them
from a first-in first-out queue: a request that arrives while a seek is under way waits
until that seek has completed (|PES| within the settle band for :data:`SETTLE_HOLD_S`),
and starts at the next servo sample; so seeks completed measure throughput and the
requests' latency (arrival to completion) the queueing.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np

from adcs_mj.config import DriveConfig
from adcs_mj.constants import MODE_DETENT, STANDARD_GRAVITY_M_S2
from adcs_mj.controllers.gain import Gain
from adcs_mj.errors import ScenarioError
from adcs_mj.physics.model import physics_model
from adcs_mj.physics.plant import DrivePlant
from adcs_mj.physics.rack import RackConfig, RackModel, build_rack_model
from adcs_mj.physics.sensors import delay_split
from adcs_mj.simulation.engine import (
    Engine,
    World,
    _check_seed,
    _Prepared,
    sample_count,
)
from adcs_mj.simulation.scenarios import Scenario
from adcs_mj.simulation.stepper import DriveIO, step_period, warning_text

__all__ = ["WORKLOADS", "RackStepper", "workload_targets", "drive_seed", "run_rack",
           "check_rack_memory", "check_rack_targets", "rack_gain",
           "rack_metrics", "WRITE_FAULT_TRACKS", "SETTLE_HOLD_S", "SETTLE_TRACKS"]

WORKLOADS = ("random-seeks", "idle-victim", "sync-seeks")
#: Write-fault threshold: a track-following |PES| beyond it inhibits writing, tracks.
WRITE_FAULT_TRACKS = 0.15
#: A seek has settled when |PES| stays within the settle band this long, s.
SETTLE_HOLD_S = 1e-3
#: The settle band of a seek's completion, tracks.
SETTLE_TRACKS = 0.1


def drive_seed(seed: int, i: int, stream: int = 0) -> int:
    """Seed of drive i's stream (0: sensor noise, 1: workload) from the run's seed."""
    return int(np.random.SeedSequence([seed, i, stream]).generate_state(1)[0])


def _poisson_times(rng, rate_hz: float, duration_s: float) -> np.ndarray:
    if rate_hz <= 0:
        return np.zeros(0)
    # enough exponential gaps to pass the end with overwhelming probability
    n = int(rate_hz * duration_s + 10 * math.sqrt(rate_hz * duration_s + 1) + 10)
    t = np.cumsum(rng.exponential(1.0 / rate_hz, n))
    return t[t < duration_s]


def workload_targets(workload: str, n_drives: int, *, seek_rate_hz: float,
                     max_tracks: int, duration_s: float, sample_rate_hz: float,
                     seed: int, victim: int = 0) -> list[tuple[tuple[int, float], ...]]:
    """Per-drive request streams ``((arrival_sample, target_tracks), ...)`` of a workload.

    The targets accumulate the seeks (each request moves the heads by its length from
    the previous request's track); :func:`run_rack` queues them, so a request's start
    is its arrival or the previous seek's completion, whichever is later.

    Parameters
    ----------
    workload : {"random-seeks", "idle-victim", "sync-seeks"}
        Every drive seeks on its own; all but ``victim`` seek while it track-follows;
        all but ``victim`` seek at the same instants, same length and direction (the
        worst case for the victim).
    n_drives : int
    seek_rate_hz : float
        Poisson arrival rate of seeks per drive, Hz (> 0, at most ``sample_rate_hz``).
    max_tracks : int
        Seek lengths are uniform in 1..max_tracks, tracks.
    duration_s, sample_rate_hz : float
        Run length (s) and servo rate (Hz): arrivals fall on the next servo sample.
    seed : int
        The run's seed; drive i draws from :func:`drive_seed` ``(seed, i, 1)``.
    victim : int
        The track-following drive of ``idle-victim`` and ``sync-seeks``.

    Raises
    ------
    ScenarioError
        Naming ``--workload``, ``seed``, ``duration_s`` (not a finite time > 0, or a
        run of ``n_drives`` that cannot fit in memory: :func:`check_rack_memory`),
        ``--seek-rate``, ``max_tracks`` or ``victim`` (the command line names their flags;
        the two flags are named here because ``sweep --scenario rack`` reports them too,
        and its rack factors have no flag to map to yet).
    """
    if workload not in WORKLOADS:
        raise ScenarioError("--workload", workload, f"one of {list(WORKLOADS)}")
    seed = _check_seed("seed", seed)
    check_rack_memory(n_drives, duration_s, sample_rate_hz)  # before drawing the streams
    if not (math.isfinite(seek_rate_hz) and 0 < seek_rate_hz <= sample_rate_hz):
        # beyond one request per servo sample the queue only grows (and 1e12 Hz asked
        # numpy for 75 GiB of arrival times)
        raise ScenarioError("--seek-rate", seek_rate_hz, f"a finite rate > 0 Hz, at most the "
                            f"servo rate ({sample_rate_hz:g} Hz)")
    if isinstance(max_tracks, bool) or int(max_tracks) != max_tracks or max_tracks < 1:
        raise ScenarioError("max_tracks", max_tracks, "an integer >= 1")
    if workload != "random-seeks" and not 0 <= victim < n_drives:
        raise ScenarioError("victim", victim, f"a drive index from 0 to {n_drives - 1}")

    n_samples = int(round(duration_s * sample_rate_hz))

    def to_schedule(times, lengths, signs):
        k = np.ceil(times * sample_rate_hz - 1e-9).astype(int)
        out, target = [], 0.0
        for kk, ln, sg in zip(k, lengths, signs, strict=True):
            if kk >= n_samples:
                break
            target += float(sg * ln)  # two arrivals in one period: both queue
            out.append((int(kk), target))
        return tuple(out)

    scheds = []
    if workload == "sync-seeks":
        rng = np.random.default_rng(drive_seed(seed, n_drives, 1))
        t = _poisson_times(rng, seek_rate_hz, duration_s)
        ln = rng.integers(1, int(max_tracks) + 1, len(t))
        sg = rng.choice([-1.0, 1.0], len(t))
        shared = to_schedule(t, ln, sg)
        return [() if i == victim else shared for i in range(n_drives)]
    for i in range(n_drives):
        if workload == "idle-victim" and i == victim:
            scheds.append(())
            continue
        rng = np.random.default_rng(drive_seed(seed, i, 1))
        t = _poisson_times(rng, seek_rate_hz, duration_s)
        scheds.append(to_schedule(t, rng.integers(1, int(max_tracks) + 1, len(t)),
                                  rng.choice([-1.0, 1.0], len(t))))
    return scheds


def check_rack_memory(n_drives: int, duration_s: float, sample_rate_hz: float, *,
                      held: int = 1) -> int:
    """Refuse a rack run that cannot fit in memory (N drives' signals held at once).

    Parameters
    ----------
    n_drives : int
        Drives of the rack (each keeps every signal at every sample).
    duration_s, sample_rate_hz : float
        Simulated time (s, finite and > 0) and servo rate (Hz).
    held : int
        Such runs held in memory at the same time (e.g. 2 for without | with ADCS).

    Returns
    -------
    int
        The run's servo samples.

    Raises
    ------
    ScenarioError
        Naming ``duration_s``: not a finite time > 0, or more than
        :data:`~adcs_mj.budget.MEMORY_SHARE` of the available memory.
    """
    from adcs_mj.budget import (
        BYTES_PER_SAMPLE,
        MEMORY_SHARE,
        available_memory_bytes,
        human_bytes,
    )

    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) or \
            not (math.isfinite(duration_s) and duration_s > 0):
        raise ScenarioError("duration_s", duration_s, "a finite simulated time > 0 s")
    n = int(round(duration_s * sample_rate_hz))
    worlds = max(1, int(n_drives)) * max(1, int(held))
    need, avail = n * BYTES_PER_SAMPLE * worlds, available_memory_bytes()
    if need > MEMORY_SHARE * avail:
        fits = MEMORY_SHARE * avail / (BYTES_PER_SAMPLE * worlds * sample_rate_hz)
        raise ScenarioError("duration_s", duration_s,
                            f"a rack run that fits in memory: {worlds} drive runs of "
                            f"{n:.3g} samples need {human_bytes(need)}, "
                            f"{human_bytes(avail)} available (at most ~{fits:.3g} s of "
                            "simulated time)")
    return n


def check_rack_targets(cfg, targets) -> None:
    """Refuse requests whose tracks leave the arm's stroke (as a single seek is refused).

    ``cfg`` is every drive's configuration, or one per drive; ``targets`` the drives'
    request streams.

    The targets accumulate the seeks (:func:`workload_targets`), so long seeks or a long
    run walk them off the disk.

    Raises
    ------
    ScenarioError
        Naming ``targets``, the first target beyond the stroke and what helps.
    """
    from adcs_mj.simulation.scenarios import ARM_STROKE_RAD

    targets = list(targets)
    cfgs = [cfg] * len(targets) if isinstance(cfg, DriveConfig) else list(cfg)
    for i, (c, sched) in enumerate(zip(cfgs, targets, strict=True)):
        stroke = ARM_STROKE_RAD * c.servo.tracks_per_rad
        for _, tt in sched:
            if abs(tt) > stroke:
                raise ScenarioError("targets", float(tt), f"requests within the arm's "
                                    f"stroke, |track| <= {stroke:.0f} (drive {i}'s walk of "
                                    "seeks leaves it: a smaller --max-tracks or a shorter "
                                    "--duration)")


def rack_gain(cfg: DriveConfig, gain) -> float:
    """A rack drive's ADCS gain L as a number (``"opt"``: ``L_opt``; 0: no ADCS).

    Raises
    ------
    ScenarioError
        Naming ``gain``: not ``"opt"`` or a finite number >= 0. ``"adaptive"`` too: a
        rack's drives run the static gain (the engine would run ``L_opt`` unadapted and
        the record would say ``adaptive``).
    """
    try:
        resolved = Gain.resolve(cfg, gain, text=True, adaptive=True)
    except ScenarioError:
        raise ScenarioError("gain", gain, "'opt', 0 or a finite number >= 0") from None
    if resolved.adaptive:
        raise ScenarioError("gain", gain, "'opt', 0 or a finite number >= 0 (a rack's "
                            "drives run the static ADCS gain; 'adaptive' is for one drive)")
    return resolved.value


class RackStepper(DriveIO):
    """N drives in one ``MjData``: a :class:`~adcs_mj.simulation.stepper.DriveIO` stepper.

    Its state rows are gathered out of the rack's ``MjData`` into the single-drive
    layout after every period; the channel is always used (``pass_through`` off).

    Parameters
    ----------
    preps : list of _Prepared
        One per drive, in drive order; their ``plant`` is the single-drive mounted
        model whose layout the logs use.
    channel : AccelerometerChannel
        Over the N drives' configurations and seeds.
    rack_model : RackModel
    settle_tracks, hold : float, int
        A seek has completed when |PES| has stayed within ``settle_tracks`` for
        ``hold`` samples; the next queued request (``extra["queue"]`` of each prep,
        ``((arrival_sample, target), ...)``) starts at the following sample
        (:meth:`due_targets`).
    """

    def __init__(self, preps: list[_Prepared], channel, rack_model: RackModel, *,
                 settle_tracks: float = SETTLE_TRACKS, hold: int = 20):
        rm, ref = rack_model, preps[0].plant
        m = rm.model
        self.m, self.d, self.rm = m, mujoco.MjData(m), rm
        d = self.d
        mujoco.mj_resetData(m, d)
        mujoco.mj_forward(m, d)
        nw = rm.rack.drives
        self.n_worlds = nw
        cfg0 = preps[0].cfg
        for p in preps:
            if p.cfg.steps_per_sample != cfg0.steps_per_sample or \
                    delay_split(p.cfg) != delay_split(cfg0):
                raise ScenarioError("servo.sample_rate_hz", p.cfg.servo.sample_rate_hz,
                                    "one servo rate and sensor delay for every drive of a rack")
        self.qidx, self.vidx = self._joint_maps(ref, nw)
        self.sidx = self._sensor_maps(ref, nw)
        self._q = np.zeros(m.nq + 1)  # the last slot is the zero of a missing joint
        self._v = np.zeros(m.nv + 1)
        self._s = np.zeros(m.nsensordata + 1)
        self.qpos = np.empty(self.qidx.shape)
        self.qvel = np.empty(self.vidx.shape)
        self.sens = np.empty(self.sidx.shape)
        self.time = np.zeros(nw)  # s (a reset world's clock falls behind)
        self.alive = np.ones(nw, bool)
        self.rack_ivcm = rm.vcm_ctrl_adr  # the coils' controls in the rack's MjData
        # the pair's sensing and transverse axes in the rack's sensordata, (4, N)
        self._pair_adr = np.stack([rm.accel_a_adr, rm.accel_b_adr, rm.accel_a_adr + 1,
                                   rm.accel_b_adr + 1])
        self._gather()
        self.bind_io(preps, channel, pass_through=False)
        self.fresh = True
        self.rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        # the request queues: the head's arrival sample per drive (inf: none left)
        self.queue = [tuple(p.extra.get("queue", ())) for p in preps]
        self._qi = np.zeros(nw, int)
        self._next_k = np.array([q[0][0] if q else np.inf for q in self.queue], float)
        self.busy = np.zeros(nw, bool)
        self.inband = np.zeros(nw, int)  # samples in a row within the settle band
        self.band, self.hold = float(settle_tracks), int(hold)

    def _resolve_joint(self, name: str, i: int) -> str:
        return {"frame_x": "cage_x", "frame_y": "cage_y",
                "frame_theta": "cage_theta"}.get(name, f"d{i}_{name}")

    def _joint_maps(self, ref: DrivePlant, nw: int):
        m, mr = self.m, ref.model
        q = np.full((nw, mr.nq), m.nq)
        v = np.full((nw, mr.nv), m.nv)
        for j in range(mr.njnt):
            name = mujoco.mj_id2name(mr, mujoco.mjtObj.mjOBJ_JOINT, j)
            for i in range(nw):
                jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, self._resolve_joint(name, i))
                if jid >= 0:
                    q[i, mr.jnt_qposadr[j]] = m.jnt_qposadr[jid]
                    v[i, mr.jnt_dofadr[j]] = m.jnt_dofadr[jid]
        return q, v

    def _sensor_maps(self, ref: DrivePlant, nw: int):
        m, mr = self.m, ref.model
        s = np.full((nw, mr.nsensordata), m.nsensordata)
        for k in range(mr.nsensor):
            name = mujoco.mj_id2name(mr, mujoco.mjtObj.mjOBJ_SENSOR, k)
            a, dim = mr.sensor_adr[k], mr.sensor_dim[k]
            for i in range(nw):
                sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"d{i}_{name}")
                if sid >= 0:
                    s[i, a:a + dim] = m.sensor_adr[sid] + np.arange(dim)
        return s

    def _gather(self) -> None:
        d = self.d
        self._q[:-1], self._v[:-1], self._s[:-1] = d.qpos, d.qvel, d.sensordata
        np.take(self._q, self.qidx, out=self.qpos)
        np.take(self._v, self.vidx, out=self.qvel)
        np.take(self._s, self.sidx, out=self.sens)
        self.time[:] = d.time

    def measure(self):
        out = super().measure()
        self.inband = np.where(np.abs(out[0]) < self.band, self.inband + 1, 0)
        return out

    def due_targets(self, k: int) -> list | None:
        """The queued requests that start at sample k, ``[(drive, target), ...]``.

        A busy drive whose |PES| stayed within the band for ``hold`` samples up to k-1
        has completed its seek; an idle drive starts its queue's head once it has
        arrived (arrival <= k).
        """
        done = self.busy & (self.inband >= self.hold)
        if done.any():
            self.busy[done] = False
        go = ~self.busy & (self._next_k <= k)
        if not go.any():
            return None
        out = []
        for j in np.flatnonzero(go):
            q, i = self.queue[j], self._qi[j]
            out.append((int(j), float(q[i][1])))
            self._qi[j] = i + 1
            self._next_k[j] = q[i + 1][0] if i + 1 < len(q) else np.inf
        self.busy[go] = True
        self.inband[go] = 0
        return out

    def impulse(self, j: int, imp) -> None:
        raise ScenarioError("impulses", imp, "none in a rack run")

    def command(self, k: int, current_a) -> None:
        self.d.ctrl[self.rack_ivcm] = np.where(self.alive, current_a, 0.0)

    def advance(self) -> None:
        step_period(self.m, self.m, self.d, self.nstep, self.read_after,
                    reuse_forward=self.fresh and self.rk4, push=self._push,
                    push_at_end=True)
        self.fresh = True
        self._gather()

    def _push(self) -> None:
        # mid-period too: the rack's own buffer, not the rows gathered at the sample
        self.channel.push(*self.d.sensordata[self._pair_adr])

    def warned(self) -> str | None:
        return warning_text(self.d)


def run_rack(cfg: DriveConfig, rack: RackConfig, *, duration_s: float,
             targets=None, gain="opt", filter=None, seed: int = 0,
             signals: str = "all", progress=None,
             settle_tracks: float = SETTLE_TRACKS) -> list:
    """Simulate a rack: every drive's servo and ADCS in one world.

    Parameters
    ----------
    cfg : DriveConfig or sequence of DriveConfig
        The drive (for all) or one per drive.
    rack : RackConfig
    duration_s : float
        Simulated time, s.
    targets : sequence of schedules, optional
        Per drive the requests ``((arrival_sample, target_tracks), ...)``
        (:func:`workload_targets`), served first in first out: a request starts at its
        arrival or at the sample after the previous seek completed (|PES| within
        ``settle_tracks`` for :data:`SETTLE_HOLD_S`), whichever is later. Default:
        every drive track-follows on track 0.
    gain : "opt", float or sequence
        ADCS gain L for every drive, or one per drive (0: no ADCS).
    filter : str, float or None
        ADCS sensor filter (``None``: the configuration's).
    seed : int
        Drive i's sensor noise is seeded with :func:`drive_seed` ``(seed, i)``.
    signals : {"all", "metrics"}
    settle_tracks : float
        The settle band of a seek's completion, tracks.

    Returns
    -------
    list of SimulationResult
        One per drive; its signals carry ``target_tracks``, the target in effect at
        each sample (its changes are the requests' starts).
    """
    seed = _check_seed("seed", seed)
    n = rack.drives
    c0 = cfg if isinstance(cfg, DriveConfig) else next(iter(cfg), None)
    if c0 is not None:  # every drive at once: N times what one drive's check counts
        check_rack_memory(n, duration_s, c0.servo.sample_rate_hz)
    cfgs = [cfg] * n if isinstance(cfg, DriveConfig) else list(cfg)
    gains = list(gain) if isinstance(gain, (list, tuple, np.ndarray)) else [gain] * n
    targets = [()] * n if targets is None else [tuple(t) for t in targets]
    if len(gains) != n or len(targets) != n or len(cfgs) != n:
        raise ScenarioError("drives", n, "one configuration, gain and schedule per drive")
    lgains = [rack_gain(c, g) for c, g in zip(cfgs, gains, strict=True)]  # before building
    check_rack_targets(cfgs, targets)
    rm = build_rack_model(rack, cfgs)
    refs: dict = {}
    preps = []
    for i, c in enumerate(cfgs):
        ref = refs.get(c)
        if ref is None:
            ref = DrivePlant.from_model(physics_model(c, "mounted", hammer=False), c)
            refs[c] = ref
        scn = Scenario(name="rack", duration_s=duration_s)
        ns = sample_count(c, scn)
        ks = [k for k, _ in targets[i]]
        for k in ks:
            if not 0 <= k < ns:
                raise ScenarioError("targets", k, f"a sample from 0 to {ns - 1}")
        if ks != sorted(ks):
            raise ScenarioError("targets", ks, "arrival samples in increasing order")
        world = World(c, scn, gains[i], filter, drive_seed(seed, i))
        preps.append(_Prepared(i, world, c, lgains[i],
                               c.sensor.filter if filter is None else filter, ref, ns,
                               np.arange(ns) * c.servo.sample_period_s, None, {}, None,
                               None, None, None, extra={"queue": targets[i]}))
    if len({p.n_samples for p in preps}) != 1:
        raise ScenarioError("servo.sample_rate_hz", [c.servo.sample_rate_hz for c in cfgs],
                            "one servo rate for every drive of a rack")
    hold = max(1, int(round(SETTLE_HOLD_S * cfgs[0].servo.sample_rate_hz)))
    engine = Engine(preps, signals=signals, name_worlds=True, progress=progress,
                    stepper=lambda pr, ch: RackStepper(pr, ch, rm, settle_tracks=settle_tracks,
                                                       hold=hold))
    return [res for res, _ in engine.run()]


def _settle_index(pes: np.ndarray, k0: int, k1: int, band: float, hold: int) -> int | None:
    """First sample in [k0, k1) from which |pes| stays within band for ``hold`` samples."""
    inside = np.abs(pes[k0:k1]) < band
    if inside.size < hold:
        return None
    run = np.convolve(inside.astype(int), np.ones(hold, int), "valid")
    ok = np.flatnonzero(run == hold)
    return k0 + int(ok[0]) if ok.size else None


def rack_metrics(res, schedule=(), *, settle_tracks: float = SETTLE_TRACKS,
                 write_fault_tracks: float = WRITE_FAULT_TRACKS) -> dict:
    """One drive's rack metrics from its run.

    The seeks' starts are the changes of the signal ``target_tracks`` (each request
    moves the target by at least one track), paired in order with the requests of
    ``schedule`` (first in, first out). A seek completes ``hold`` = :data:`SETTLE_HOLD_S`
    after its settling (|PES| within ``settle_tracks`` for the hold), the instant the
    drive's queue moves on. Track following is every sample from a seek's settling to
    the next start; a drive without seeks track-follows throughout.

    Parameters
    ----------
    res : SimulationResult
        One drive of :func:`run_rack`.
    schedule : sequence
        That drive's requests ``((arrival_sample, target_tracks), ...)``.
    settle_tracks, write_fault_tracks : float
        Settle band and write-fault threshold, tracks.

    Returns
    -------
    dict
        ``pes_sigma_tracks``, ``pes_3sigma_tracks``, ``pes_peak_tracks`` (while track
        following; None if it never does), ``offtrack_fraction`` (|PES| above
        ``write_fault_tracks`` while track following), ``track_following_fraction``,
        ``seeks_commanded`` (requests arrived), ``seeks_started``, ``seeks_completed``,
        ``queue_length_end`` (arrived, not started), ``settle_ms_mean`` (start to
        settling, ms), ``mean_wait_s`` (arrival to start, started requests),
        ``mean_latency_s`` (arrival to completion, completed requests; None without
        one), ``cage_angacc_peak_rad_s2``, ``cage_acc_peak_g`` (at the drive's frame).
    """
    sig = res.signals
    pes = sig["pes_tracks"]
    n = len(pes)
    period = 1.0 / res.config.servo.sample_rate_hz
    hold = max(1, int(round(SETTLE_HOLD_S / period)))
    arrivals = [int(k) for k, _ in schedule]
    tgt = sig.get("target_tracks")
    if tgt is None:  # no target log: every request started on arrival
        ks = list(arrivals)
    else:
        t0 = float(res.scenario.target_tracks)
        ks = [int(k) for k in np.flatnonzero(np.diff(tgt, prepend=t0) != 0)]
    if len(ks) > len(arrivals):
        raise ValueError(f"{len(ks)} seeks started but only {len(arrivals)} requests given")
    tf = np.zeros(n, bool)
    if not ks or ks[0] > 0:
        tf[:ks[0] if ks else n] = True
    settles, latency, waits = [], [], []
    for a, k0 in enumerate(ks):
        waits.append((k0 - arrivals[a]) * period)
        k1 = ks[a + 1] if a + 1 < len(ks) else n
        ks_ = _settle_index(pes, k0, k1, settle_tracks, hold)
        if ks_ is not None:
            settles.append((ks_ - k0) * period * 1e3)
            latency.append((ks_ + hold - arrivals[a]) * period)
            tf[ks_:k1] = True
    mode = sig["mode"]
    tf &= mode == MODE_DETENT
    p = pes[tf]
    fa = sig.get("frame_accel_sensed")
    out = {
        "pes_sigma_tracks": float(np.std(p)) if p.size else None,
        "pes_3sigma_tracks": float(3 * np.std(p)) if p.size else None,
        "pes_peak_tracks": float(np.max(np.abs(p))) if p.size else None,
        "offtrack_fraction": float(np.mean(np.abs(p) > write_fault_tracks)) if p.size
        else None,
        "track_following_fraction": float(np.mean(tf)),
        "seeks_commanded": len(arrivals),
        "seeks_started": len(ks),
        "seeks_completed": len(settles),
        "queue_length_end": len(arrivals) - len(ks),
        "settle_ms_mean": float(np.mean(settles)) if settles else None,
        "mean_wait_s": float(np.mean(waits)) if waits else None,
        "mean_latency_s": float(np.mean(latency)) if latency else None,
    }
    if fa is not None:
        out["cage_angacc_peak_rad_s2"] = float(np.max(np.abs(fa[:, 2])))
        out["cage_acc_peak_g"] = float(np.max(np.hypot(fa[:, 0], fa[:, 1]))
                                       / STANDARD_GRAVITY_M_S2)
    return out


def with_cage(rack: RackConfig, cage: str) -> RackConfig:
    """The same rack with another cage mode (``"compliant"`` or ``"rigid"``)."""
    return replace(rack, cage=cage)

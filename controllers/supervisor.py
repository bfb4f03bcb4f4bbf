"""The ADCS supervisor: fade a failing accelerometer's feed out, and back in when healthy.

``adcs.supervisor = "on"`` wraps the digital ADCS path of :class:`DriveServo`
(:class:`SupervisedDriveServo`). Each sample the supervisor sees only what the servo
sees -- the two readings ``a_A``, ``a_B``, the track error and the feed ``v`` the path
computes from them -- and scales the feed by a fade factor ``f`` in [0, 1]:
``i = clip(K_amp (u + f v))``. Its rules (thresholds ``adcs.supervisor_*``, defaults
and reasoning in ``docs/faults.md``):

1. **Rail**: a reading at ``supervisor_rail_fraction`` of the sensor's rail (its
   range, ``sensor.range_g``, else the converter's ``adc_range_g``) or beyond; a chain
   without either has no rail.
2. **Physical bounds**: the pair's common reading ``(a_A + a_B) / 2`` beyond
   ``supervisor_common_bound_g``, or its differential ``(a_A - a_B) / s`` beyond
   ``supervisor_angular_bound_rad_s2``.
3. **Jump**: one reading changes between two samples by more than
   ``supervisor_jump_g``, or by more than ten rms of its own recent changes, plus the
   most the coil's last current step can explain (its reaction on the HDA,
   ``(|y_dd| + 0.1 m |theta_dd|)`` per A of the plant's feedthrough) and 0.005 g,
   while the other changes by at most a tenth of that and stays within four rms of its
   own recent changes (a knock on the rigid HDA moves both). With snubbers, the rule
   rests while the pair reads half the acceleration that puts the HDA at its stops
   (``w^2 gap`` along x/y, ``w_r^2 gap / lever`` in rotation): a stop's contact can
   jump one reading alone. Both readings, less rule 7's predicted reaction, changing by
   more than ``supervisor_jump_g`` two samples running: noise on the pair
   (``jump_both``); one reading's second difference an outlier while the other's is
   not: a step in its sensitivity (``kink_a``, ``kink_b``); both kinking by the same
   share of their own readings: a step in both (``kink_both``,
   :meth:`AdcsSupervisor._kink_rule`).
4. **Frozen**: one reading exactly constant for ``supervisor_frozen_s`` while the other
   moved by more than ``supervisor_motion_g`` since it froze (a stuck, dropped-out or
   railed sensor; a healthy one always moves with its partner, noise or not); three
   times that window with a converter, in whose counts a healthy reading may dwell.
   Both readings constant while the coil's current moved enough that its reaction
   would have changed their difference by 0.001 g (or four counts): both frozen.
5. **Worse than off**: the servo's loop is linear in the feed, so the model knows what
   the track error would be without it. With ``y`` the response of the sampled detent
   loop without ADCS (:func:`adcs_mj.analytic.discrete.sampled_voltage_path`, the coil's
   reaction on the HDA included) to the feed actually applied, ``pes - y`` is the track
   error without ADCS and ``pes - y + y_full`` with the full feed. Their exponentially
   weighted mean squares (time constant ``supervisor_window_s``) are compared: the
   full feed trips when ``ms_on > worse_ratio^2 ms_off + floor^2``, and may come back
   only while ``ms_on <= better_ratio^2 ms_off + floor^2`` (the hysteresis).
6. **Feed correlation**: the track error explained by the feed,
   ``pes_on ~ beta y_full``: a correlation above ``supervisor_correlation`` with
   ``|beta| > supervisor_feed_error`` (and the explained part above the floor) means
   the feed is off by ``-beta / (1 + beta)`` of itself (a right feed leaves a track
   error uncorrelated with it).
7. **Reaction**: the readings against what the servo's own current makes them read
   (its reaction on the HDA, :func:`_reaction_model`), in a seek:
   :meth:`AdcsSupervisor._reaction_rule`; ADCS comes back only once the channel that
   fired is judged right again.

Rules 5 and 6 are judged in track following with the current within its limit (the
loop linear in the feed), from one window after the start of a run on track and from
``supervisor_settle_s`` plus a window after a seek (the model starts at the detent
switch and cannot see the feeds of the seek before).

A trip fades the feed out over ``supervisor_fade_out_s`` (raised cosine: no step into
the coil) -- after rules 1-4 and 7 the last trusted feed, so that no suspect reading is
passed on (after rule 6 with the full feed not worse than none, over
``supervisor_fade_out_slow_s``: a feed up to twice the right one errs less as it
falls); once rules 1-4 are clear and rule 5 judges the full feed not worse than off
(rule 6 clear) for ``supervisor_hold_s``, it fades back in over
``supervisor_fade_in_s``; a rule that fires while fading in fades it out again. With
healthy sensors ``f`` stays exactly 1.0, so the applied feed is ``v`` itself and the
run equals the unsupervised one bit for bit.

States (telemetry ``supervisor_state``): 0 trusted, 1 fading out, 2 off, 3 fading in;
``supervisor_reason`` the code of :data:`REASONS` behind the latest change.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from adcs_mj.accel_pair import angular_acceleration
from adcs_mj.config import DriveConfig
from adcs_mj.constants import STANDARD_GRAVITY_M_S2
from adcs_mj.errors import ScenarioError

from .protocol import MODE_DETENT
from .servo import DriveServo

__all__ = ["AdcsSupervisor", "SupervisedDriveServo", "STATES", "REASONS",
           "TRUSTED", "FADING_OUT", "OFF", "FADING_IN", "rail_m_s2"]

TRUSTED, FADING_OUT, OFF, FADING_IN = 0, 1, 2, 3
#: State names by code (the JSON's ``supervisor_events``).
STATES = ("trusted", "fading_out", "off", "fading_in")
#: Lever arm bounding the sensors' distance from the HDA's mount centre, m: the coil
#: reaction's share of a reading's jump is at most ``(|y_dd| + lever |theta_dd|)`` per A.
REACTION_LEVER_M = 0.1
#: A jump is one sensor's alone if the other's change stays within this many rms of
#: its own recent sample-to-sample changes (plus the coil's share and
#: :data:`QUIET_FLOOR_G`): a knock on the rigid HDA moves both.
QUIET_SIGMAS = 4.0
QUIET_FLOOR_G = 0.005
#: ... and by at most this share of the jump (a rotation about a point near one sensor
#: moves the other a little; a fault leaves it alone).
JUMP_ALONE = 0.1
#: With a converter (``sensor.adc_bits > 0``) the frozen window is this many times
#: ``supervisor_frozen_s``: noise of 0.7 counts rms leaves a reading in one count for
#: 10 samples with probability ~3e-4, for 30 with ~4e-11.
QUANTISED_FROZEN = 3
#: Both readings constant: frozen if the coil's reaction would have moved their
#: difference by this much (or by four converter counts), g.
BOTH_FROZEN_G = 1e-3
#: A change this many rms of a reading's own recent changes (plus the coil's share and
#: :data:`QUIET_FLOOR_G`) is a jump too, if smaller than ``supervisor_jump_g``: a step in
#: the sensitivity of a sensor reading a few hundredths of a g.
OUTLIER_SIGMAS = 10.0
#: The kink test allows this share of the coil's last current steps' reaction (the
#: model's error with a sheet's gain errors of a few %).
KINK_MODEL_SHARE = 0.1
#: Both kink: each reading at least this many kink floors, the share of it that kinked
#: within these bounds (a step of 1.25x to 5x: (k - 1) / k) and the two shares within
#: this fraction of each other.
KINK_READING = 4.0
KINK_SHARES = (0.2, 0.8)
KINK_AGREE = 0.1
#: With snubbers, the jump rule rests while the pair reads at least this share of the
#: acceleration that puts the HDA at its stops (``w^2 gap``, ``w_r^2 gap / lever``).
CONTACT_GATE = 0.5
#: Reasons by code: why the latest state change happened.
REASONS = ("none", "rail", "common_bound", "angular_bound", "frozen_a", "frozen_b",
           "frozen_both", "jump_a", "jump_b", "worse_than_off", "feed_correlation",
           "healthy", "reaction", "reaction_a", "reaction_b", "jump_both", "kink_a", "kink_b",
           "kink_both")
_R = {name: i for i, name in enumerate(REASONS)}
#: The rules on the readings (1-4): after them the last trusted feed fades out.
_READING_RULES = frozenset(_R[n] for n in ("rail", "common_bound", "angular_bound",
                                          "frozen_a", "frozen_b", "frozen_both",
                                          "jump_a", "jump_b", "reaction", "reaction_a",
                                          "reaction_b", "jump_both", "kink_a", "kink_b",
                                          "kink_both"))


def rail_m_s2(cfg: DriveConfig) -> float:
    """The sensors' rail, m/s^2: ``sensor.range_g``, else ``adc_range_g``, else 1000 g."""
    from adcs_mj.physics.faults import DEFAULT_RAIL_G

    se = cfg.sensor
    g = se.range_g if se.range_g > 0 else se.adc_range_g if se.adc_range_g > 0 \
        else DEFAULT_RAIL_G
    return g * STANDARD_GRAVITY_M_S2


@functools.lru_cache(maxsize=64)
def _loop_model(cfg: DriveConfig):
    """The sampled detent loop without ADCS, amplifier-input volts to Xe (per drive)."""
    from adcs_mj.analytic.discrete import sampled_voltage_path
    from adcs_mj.analytic.loop import PLANT_OUTPUTS, plant_matrices

    A, B, C, _, _ = sampled_voltage_path(cfg, 0.0, "none", outputs=("Xe",))
    du = plant_matrices(cfg).Du[:, 0]
    # the most one ampere of current step can jump a reading (its reaction on the HDA)
    c = abs(du[PLANT_OUTPUTS.index("theta_hda_dd")])  # rad/s^2 per A
    k = abs(du[PLANT_OUTPUTS.index("y_dd")]) + REACTION_LEVER_M * c
    return A, B[:, 0].copy(), C[0].copy(), float(k), float(c)


@functools.lru_cache(maxsize=64)
def _reaction_model(cfg: DriveConfig):
    """What the coil current alone makes the sensors read, sampled (per drive).

    ``x_k = A x_{k-1} + B i_{k-1}``, ``p_k = C x_k + D i_{k-1}``: the readings at sample
    ``k`` see the current held since sample ``k - 1`` (zero-order hold), its reaction
    ``-K_t i`` on the HDA through the mounts and the HDA's inertia
    (:func:`adcs_mj.analytic.loop.plant_matrices`). Rows of ``p``: the angular
    acceleration (rad/s^2), then the readings of A and B (m/s^2,
    :func:`adcs_mj.physics.sensors.sensor_levers`). ``None`` where the model cannot
    say (a flexible HDA).
    """
    from scipy.linalg import expm

    from adcs_mj.analytic.loop import PLANT_OUTPUTS, plant_matrices
    from adcs_mj.physics.sensors import sensor_levers

    levers = None if cfg.hda.flexible.enabled else sensor_levers(cfg)
    if levers is None:
        return None
    p = plant_matrices(cfg)
    n, h = p.A.shape[0], cfg.servo.sample_period_s
    m = expm(np.block([[p.A, p.Bu], [np.zeros((1, n + 1))]]) * h)
    rows = [PLANT_OUTPUTS.index(k) for k in ("theta_hda_dd", "x_dd", "y_dd")]
    # [theta_dd, x_dd, y_dd] -> [theta_dd, a_A, a_B], each reading with the share
    # transverse_sensitivity of its perpendicular axis (the part's spec, like its range)
    ax = levers[:, 0] + cfg.sensor.transverse_sensitivity * levers[:, 1]
    to_reading = np.array([[1.0, 0.0, 0.0],
                           [ax[0, 2], ax[0, 0], ax[0, 1]],
                           [ax[1, 2], ax[1, 0], ax[1, 1]]])
    return (m[:n, :n].copy(), m[:n, n].copy(), to_reading @ p.C[rows],
            to_reading @ p.Du[rows, 0])


def _samples(seconds: float, period: float) -> int:
    return max(1, int(round(seconds / period)))


class AdcsSupervisor:
    """The supervisor of one drive's ADCS feed (module docstring).

    Parameters
    ----------
    cfg : DriveConfig
        The drive (``adcs.supervisor_*``, the sensor's rail and separation, the loop).

    Attributes
    ----------
    state : int
        :data:`TRUSTED`, :data:`FADING_OUT`, :data:`OFF` or :data:`FADING_IN`.
    reason : int
        Index into :data:`REASONS` of the latest change.
    fade : float
        The factor on the feed at the latest sample.
    """

    def __init__(self, cfg: DriveConfig):
        ad, period = cfg.adcs, cfg.servo.sample_period_s
        g = STANDARD_GRAVITY_M_S2
        # a rail only where the chain has one (an ideal sensor reads what is there)
        ranged = cfg.sensor.range_g > 0 or cfg.sensor.adc_range_g > 0
        self._rail = ad.supervisor_rail_fraction * rail_m_s2(cfg) if ranged else math.inf
        self._common = ad.supervisor_common_bound_g * g
        self._angular = ad.supervisor_angular_bound_rad_s2
        self._sep = cfg.sensor.separation_m
        self._n_frozen = _samples(ad.supervisor_frozen_s, period)
        if cfg.sensor.adc_bits > 0:  # a healthy reading may dwell in one count a while
            self._n_frozen *= QUANTISED_FROZEN
        self._jump = ad.supervisor_jump_g * g
        self._quiet = QUIET_FLOOR_G * g
        # the stops can only be reached with the mounts stretched by the gap: an HDA
        # accelerating at about w^2 gap (linear) or w_r^2 gap / lever (angular)
        self._gate_lin = self._gate_ang = math.inf
        if cfg.snubber.mode == "on":
            h, sn = cfg.hda, cfg.snubber
            w_t, w_r = 2 * math.pi * h.translation_freq_hz, 2 * math.pi * h.rotation_freq_hz
            self._gate_lin = CONTACT_GATE * w_t * w_t * sn.gap_m
            self._gate_ang = CONTACT_GATE * w_r * w_r * sn.gap_m / sn.lever_arm_m
        from adcs_mj.constants import SATURATION_FRACTION

        self._i_sat = SATURATION_FRACTION * cfg.servo.current_limit_a
        self._rho2 = ad.supervisor_correlation ** 2
        self._beta = ad.supervisor_feed_error
        self._motion = ad.supervisor_motion_g * g
        self._alpha = 1.0 - math.exp(-period / ad.supervisor_window_s)
        # judged once the feeds of the seek before (which the detent model cannot see)
        # have left the track error, and the window has filled
        self._window_n = _samples(ad.supervisor_window_s, period)
        self._settle_n = _samples(ad.supervisor_settle_s, period) + self._window_n
        self._worse2 = ad.supervisor_worse_ratio ** 2
        self._better2 = ad.supervisor_better_ratio ** 2
        self._floor2 = ad.supervisor_pes_floor_tracks ** 2
        self._hold = _samples(ad.supervisor_hold_s, period)
        self._n_fast = _samples(ad.supervisor_fade_out_s, period)
        self._n_slow = _samples(ad.supervisor_fade_out_slow_s, period)
        self._n_out = self._n_fast
        self._n_in = _samples(ad.supervisor_fade_in_s, period)
        # the sampled detent loop without ADCS, from an amplifier-input voltage to Xe
        self._A, self._B, self._C, self._k_reaction, coupling = _loop_model(cfg)
        # both frozen: the coil's reaction must have moved their difference by this much
        se = cfg.sensor
        q = 2.0 * se.adc_range_g * g / 2.0 ** se.adc_bits if se.adc_bits > 0 else 0.0
        self._di_both = max(BOTH_FROZEN_G * g, 4.0 * q) / (coupling * self._sep)
        # rule 7: the reaction of the servo's own current, predicted; judged on the rigid
        # HDA at the sample instant (a flexible one or a delayed reading: not judged)
        model = _reaction_model(cfg)
        self._react = model is not None and cfg.sensor.delay_s == 0
        self._Ar, self._Br, self._Cr, self._Dr = model or (np.zeros((1, 1)), np.zeros(1),
                                                           np.zeros((3, 1)), np.zeros(3))
        self._react_floor2 = ad.supervisor_reaction_floor_rad_s2 ** 2
        self._react_error = ad.supervisor_reaction_error
        self.reset()

    def reset(self) -> None:
        """Start a run: trusted, the model at rest."""
        self.state, self.reason, self.fade = TRUSTED, 0, 1.0
        self._x = np.zeros((self._A.shape[0], 2))  # columns: applied feed, full feed
        self._ms_off = self._ms_on = self._m_py = self._m_yy = 0.0
        self._detent_samples = 0
        self._warm = self._window_n  # on track from the start: the window alone
        self._i = [0.0, 0.0]  # the servo's current at the last two samples, A
        self._held = 0.0       # the last trusted feed, faded out after a trip
        self._phase = 0      # samples into the current fade
        self._healthy = 0    # consecutive samples fit to fade back in
        self._last = None    # previous readings
        self._frozen = [0, 0]
        self._both_jumps = 0  # consecutive samples with both readings jumping
        self._p_now = self._p_last = (0.0, 0.0)  # rule 7's predicted readings, m/s^2
        self._r_hist = [None, None]  # the readings less them, at the last two samples
        self._m_d2 = [0.0, 0.0]  # mean squares of their second differences
        self._last_reaction = 0.0  # the coil's share of the last jump allowance, m/s^2
        self._kink_n = 0  # second differences seen
        self._m_d = [0.0, 0.0]   # mean squares of each reading's sample-to-sample change
        self._ref = [0.0, 0.0]   # the partner's reading when each sensor froze
        self._iref = [0.0, 0.0]  # the servo's current then
        self._xr = np.zeros(self._Ar.shape[0])  # the HDA's response to the current
        # per channel (angular, A, B): mean squares of the prediction p, of the rest
        # r = reading - p, and their mean product
        self._m_pp, self._m_rp, self._m_rr = np.zeros(3), np.zeros(3), np.zeros(3)
        self._reaction_bad = 0  # the channel of rule 7 that fired, until judged right

    # -- the rules ------------------------------------------------------------------
    def _sensor_rule(self, a: float, b: float) -> int:
        """Rules 1-4: the code of the first that fires, 0 if none."""
        r = self._rail
        if not (-r < a < r and -r < b < r):
            return _R["rail"]
        if not abs(0.5 * (a + b)) <= self._common:
            return _R["common_bound"]
        if not abs(angular_acceleration(a, b, self._sep)) <= self._angular:
            return _R["angular_bound"]
        last = self._last
        self._last = (a, b)
        if last is None:
            return 0
        # one reading jumps alone, beyond what the coil's last current step explains (a
        # knock on the HDA -- a snubber contact -- moves both: the body is rigid)
        reaction = self._k_reaction * abs(self._i[0] - self._i[1])
        allow = self._jump + reaction
        da, db = abs(a - last[0]), abs(b - last[1])
        # "quiet": within QUIET_SIGMAS of its own recent sample-to-sample changes
        m_a, m_b = self._m_d
        quiet_a = (da <= QUIET_SIGMAS * math.sqrt(m_a) + reaction + self._quiet
                   and da <= JUMP_ALONE * db)
        quiet_b = (db <= QUIET_SIGMAS * math.sqrt(m_b) + reaction + self._quiet
                   and db <= JUMP_ALONE * da)
        al = self._alpha
        self._m_d[0] += al * (da * da - self._m_d[0])
        self._m_d[1] += al * (db * db - self._m_d[1])
        # with the HDA accelerating hard enough to be at its stops, a lone jump may be
        # a contact, not a fault (the jump rule rests until the pair reads less)
        contact = (max(abs(0.5 * (last[0] + last[1])), abs(0.5 * (a + b))) >= self._gate_lin
                   or max(abs(angular_acceleration(*last, self._sep)),
                          abs(angular_acceleration(a, b, self._sep))) >= self._gate_ang)
        (pa, pb), (qa, qb) = self._p_now, self._p_last
        # every sample, so that its history stays whole; the model's error is a share of
        # the reaction's own steps (a sheet's gain errors: a few %)
        slack = KINK_MODEL_SHARE * max(reaction, self._last_reaction)
        self._last_reaction = reaction
        kink = self._kink_rule(a - pa, b - pb, slack)
        if contact:
            self._both_jumps = 0
        else:
            # beyond the absolute jump, or an outlier among its own recent changes
            big_a = not da <= min(allow, OUTLIER_SIGMAS * math.sqrt(m_a) + reaction
                                  + self._quiet)
            big_b = not db <= min(allow, OUTLIER_SIGMAS * math.sqrt(m_b) + reaction
                                  + self._quiet)
            # both beyond the absolute jump two samples running: noise on the pair (a
            # knock jumps both once; the HDA's acceleration is smooth between knocks)
            # (less the predicted reaction of the current, rule 7's model: a noisy feed
            # moves the current, whose reaction moves both)
            ra, rb = abs(a - pa - last[0] + qa), abs(b - pb - last[1] + qb)
            self._both_jumps = self._both_jumps + 1 if (ra > self._jump and rb > self._jump) \
                else 0
            if self._both_jumps >= 2:
                return _R["jump_both"]
            if big_a and quiet_b:
                return _R["jump_a"]
            if big_b and quiet_a:
                return _R["jump_b"]
            if kink:
                return kink
        code = 0
        for i, (now, before, partner) in enumerate(((a, last[0], b), (b, last[1], a))):
            if now == before:
                if self._frozen[i] == 0:
                    self._ref[i] = partner
                    self._iref[i] = self._i[0]
                self._frozen[i] += 1
                if (self._frozen[i] >= self._n_frozen and code == 0
                        and abs(partner - self._ref[i]) > self._motion):
                    code = _R["frozen_a"] + i
            else:
                self._frozen[i] = 0
        fa, fb = self._frozen
        if code == 0 and min(fa, fb) >= self._n_frozen:
            # both constant, though the coil's current has moved since the later froze:
            # its reaction on the HDA would have moved their difference
            later = 0 if fa < fb else 1
            if abs(self._i[0] - self._iref[later]) > self._di_both:
                code = _R["frozen_both"]
        return code

    def _reaction_rule(self, a: float, b: float, detent: bool) -> int:
        """Rule 7: the readings against the predicted reaction of the servo's current.

        With ``p`` what the current alone makes a channel read (the angular
        ``(a - b) / s``, A, B) and ``r = reading - p``, a sensitivity ``k`` times the
        right one leaves ``r = (k - 1) p``. Judged in a seek, whose current is the
        servo's and large, while the predicted angular acceleration's rms is above
        ``supervisor_reaction_floor_rad_s2``: a channel fires when ``r`` follows ``p``
        by more than ``supervisor_reaction_error`` of it with the correlation of rule
        6. Not in track following: the current is small, or the feed's, whose reaction
        follows the readings whatever their sensitivity.
        """
        i_prev = self._i[0]
        x = self._Ar @ self._xr + self._Br * i_prev
        self._xr = x
        p = self._Cr @ x + self._Dr * i_prev
        self._p_last, self._p_now = self._p_now, (float(p[1]), float(p[2]))
        if not self._react:
            return 0
        r = np.array(((a - b) / self._sep, a, b)) - p
        al = self._alpha
        m_pp, m_rp, m_rr = self._m_pp, self._m_rp, self._m_rr
        m_pp += al * (p * p - m_pp)
        m_rp += al * (r * p - m_rp)
        m_rr += al * (r * r - m_rr)
        if detent or not m_pp[0] > self._react_floor2:
            # track following: the current is small, or the feed's, whose reaction
            # follows the readings whatever their sensitivity -- not judged
            return 0
        e = self._react_error
        fit = m_rp * m_rp > self._rho2 * m_rr * m_pp
        code = 0
        for j, name in enumerate(("reaction", "reaction_a", "reaction_b")):
            if abs(m_rp[j]) > e * m_pp[j] and fit[j]:
                code = _R[name]
                break
        bad = self._reaction_bad
        if code:
            self._reaction_bad = code
        elif bad:  # judged right again by the channel that fired (hysteresis: half)
            j = (_R["reaction"], _R["reaction_a"], _R["reaction_b"]).index(bad)
            if abs(m_rp[j]) <= 0.5 * e * m_pp[j]:
                self._reaction_bad = 0
        return code

    def _kink_rule(self, ra: float, rb: float, slack: float = 0.0) -> int:
        """A kink in one reading alone: its second difference an outlier.

        ``ra``, ``rb``: the readings less the predicted reaction of the current (rule
        7's model), m/s^2. The HDA's acceleration is smooth (the mounts filter the
        frame's motion), so its second difference is small; a step in one sensor's
        sensitivity ``k`` puts ``(k - 1) a`` in it at once. Fires when one is beyond
        ``OUTLIER_SIGMAS`` rms of its own recent second differences plus
        :data:`QUIET_FLOOR_G` while the other stays within ``QUIET_SIGMAS`` rms plus
        the floor and a tenth of the kink (a knock kinks both); ``slack`` (m/s^2) adds
        the model's error at a step of the current to both bounds.
        """
        h = self._r_hist
        self._r_hist = [(ra, rb), h[0]]
        if h[1] is None:
            return 0
        k2a, k2b = ra - 2.0 * h[0][0] + h[1][0], rb - 2.0 * h[0][1] + h[1][1]
        d2a, d2b = abs(k2a), abs(k2b)
        s_a, s_b = math.sqrt(self._m_d2[0]), math.sqrt(self._m_d2[1])
        al, fl = self._alpha, self._quiet + slack
        self._m_d2[0] += al * (d2a * d2a - self._m_d2[0])
        self._m_d2[1] += al * (d2b * d2b - self._m_d2[1])
        self._kink_n += 1
        if self._kink_n <= self._window_n:
            return 0  # the rms of the second differences not yet known (a noisy part)
        if (d2a > OUTLIER_SIGMAS * s_a + fl and d2b <= QUIET_SIGMAS * s_b + fl
                and d2b <= JUMP_ALONE * d2a):
            return _R["kink_a"]
        if (d2b > OUTLIER_SIGMAS * s_b + fl and d2a <= QUIET_SIGMAS * s_a + fl
                and d2a <= JUMP_ALONE * d2b):
            return _R["kink_b"]
        # both kink by the same share of their own new readings: a step k in both
        # sensitivities leaves (k - 1) / k of each (a knock from rest leaves all of it,
        # a knock in motion a share that differs between the two)
        if (d2a > OUTLIER_SIGMAS * s_a + fl and d2b > OUTLIER_SIGMAS * s_b + fl
                and abs(ra) > KINK_READING * fl and abs(rb) > KINK_READING * fl):
            ba, bb = k2a / ra, k2b / rb
            if (KINK_SHARES[0] <= ba <= KINK_SHARES[1] and KINK_SHARES[0] <= bb
                    <= KINK_SHARES[1] and abs(ba - bb) <= KINK_AGREE * max(ba, bb)):
                return _R["kink_both"]
        return 0

    def step(self, pes_tracks: float, accel_a_m_s2: float, accel_b_m_s2: float,
             feed_v: float, detent: bool) -> float:
        """The fade factor for this sample's feed (advances the supervisor).

        Parameters
        ----------
        pes_tracks : float
            Track error, tracks.
        accel_a_m_s2, accel_b_m_s2 : float
            The readings, m/s^2.
        feed_v : float
            The ADCS path's full feed for this sample, V.
        detent : bool
            Whether the servo is track following (rules 5 and 6 are judged only then).

        Returns
        -------
        float
            The feed to apply, V: ``feed_v`` itself while trusted (bit for bit),
            ``f`` times the last trusted feed while fading out, ``f * feed_v`` while
            fading in, 0 while off (``fade`` holds ``f``).
        """
        x = self._x
        worse, better, correlated, over = False, False, False, False
        # the loop is linear in the feed only while the current is within its limit
        linear = abs(self._i[0]) < self._i_sat
        if detent and linear:
            y_app, y_full = self._C @ x
            off = pes_tracks - y_app
            on = off + y_full
            al = self._alpha
            self._ms_off += al * (off * off - self._ms_off)
            self._ms_on += al * (on * on - self._ms_on)
            self._m_py += al * (on * y_full - self._m_py)
            self._m_yy += al * (y_full * y_full - self._m_yy)
            self._detent_samples += 1
            if self._detent_samples >= self._warm:
                ms_on, ms_off, floor2 = self._ms_on, self._ms_off, self._floor2
                worse = ms_on > self._worse2 * ms_off + floor2
                better = ms_on <= self._better2 * ms_off + floor2
                # the track error explained by the feed: pes ~ beta y_full, a feed off by
                # -beta / (1 + beta) of itself (0 for a right one)
                m_py, m_yy = self._m_py, self._m_yy
                if m_yy > 0.0 and m_py * m_py > floor2 * m_yy:
                    correlated = (m_py * m_py > self._rho2 * m_yy * ms_on
                                  and abs(m_py) > self._beta * m_yy)
                    better = better and not correlated
                    # a feed k times the right one leaves (f k - 1) of the error
                    # without it as f falls: no more than now while the full feed is
                    # not worse than none (k <= 2); fading slowly spares the loop a step
                    over = ms_on <= ms_off
        else:  # seeking or saturated: the model does not apply; start it afresh after
            self._detent_samples = 0
            if not detent:
                self._warm = self._settle_n
            self._ms_off = self._ms_on = self._m_py = self._m_yy = 0.0
            x[:] = 0.0
        react = self._reaction_rule(accel_a_m_s2, accel_b_m_s2, bool(detent))
        rule = self._sensor_rule(accel_a_m_s2, accel_b_m_s2)
        rule = rule or react
        better = better and not self._reaction_bad
        if rule:  # readings known bad: the shadow of the full feed restarts from reality
            x[:, 1] = x[:, 0]
            self._ms_on, self._m_py, self._m_yy = self._ms_off, 0.0, 0.0
        if rule == 0 and worse:
            rule = _R["worse_than_off"]
        elif rule == 0 and correlated:
            rule = _R["feed_correlation"]
        state = self.state
        # a feed that overcompensates fades out over supervisor_fade_out_slow_s
        slow = rule == _R["feed_correlation"] and over
        if state == TRUSTED:
            if rule:
                self._go(FADING_OUT, rule, slow=slow)
        elif state == FADING_IN:
            if rule:
                self._go(FADING_OUT, rule, keep=True, slow=slow)
        elif state == OFF:
            self._healthy = self._healthy + 1 if (rule == 0 and better) else 0
            if self._healthy >= self._hold:
                self._go(FADING_IN, _R["healthy"])
        if rule == 0 and state in (TRUSTED, FADING_IN):  # the last feed believed right
            self._held = feed_v
        f = self._advance_fade()
        self.fade = f
        # fading out after a bad reading: the last trusted feed, not the suspect one,
        # goes to zero smoothly; after a PES rule, the feed itself
        hold = self.state == FADING_OUT and self.reason in _READING_RULES
        applied = feed_v if f == 1.0 else f * (self._held if hold else feed_v)
        # the model moves on with this sample's applied and full feed (held over it)
        x[:] = self._A @ x + np.outer(self._B, (applied, feed_v))
        return applied

    def commit(self, current_a: float) -> None:
        """The current the servo commanded at this sample (for the coil-reaction rule)."""
        self._i[1] = self._i[0]
        self._i[0] = current_a

    def _go(self, state: int, reason: int, keep: bool = False, slow: bool = False) -> None:
        if state == FADING_OUT:
            self._n_out = self._n_slow if slow else self._n_fast
        if keep:  # fading in, then out again: from the factor reached, not from 1
            f = min(1.0, max(0.0, self.fade))
            self._phase = int(round(self._n_out * math.acos(2.0 * f - 1.0) / math.pi))
        else:
            self._phase = 0
        self.state, self.reason = state, reason
        self._healthy = 0

    def _advance_fade(self) -> float:
        state = self.state
        if state == TRUSTED:
            return 1.0
        if state == OFF:
            return 0.0
        self._phase += 1
        if state == FADING_OUT:
            n = self._n_out
            if self._phase >= n:
                self.state = OFF
                return 0.0
            return 0.5 * (1.0 + math.cos(math.pi * self._phase / n))
        n = self._n_in
        if self._phase >= n:
            self.state = TRUSTED
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * self._phase / n))


class SupervisedDriveServo(DriveServo):
    """:class:`DriveServo` whose digital ADCS feed passes through an :class:`AdcsSupervisor`.

    Same parameters as :class:`DriveServo` (``adcs.path = "digital"``). Telemetry adds
    ``supervisor_state``, ``adcs_fade`` and ``supervisor_reason``. A batch runs one
    supervisor per world on that world's floats, so world i equals its single run bit
    for bit.
    """

    telemetry = DriveServo.telemetry + ("supervisor_state", "adcs_fade", "supervisor_reason")

    def __init__(self, cfg: DriveConfig, **kwargs):
        if cfg.adcs.path != "digital":
            raise ScenarioError("adcs.path", cfg.adcs.path,
                                "'digital' with adcs.supervisor = 'on'")
        self._cfgs = None
        super().__init__(cfg, **kwargs)

    @classmethod
    def for_worlds(cls, cfgs, **kwargs) -> SupervisedDriveServo:
        """As :meth:`DriveServo.for_worlds`, one supervisor per world."""
        servo = super().for_worlds(cfgs, **kwargs)
        servo._cfgs = list(cfgs)
        return servo

    def reset(self, *, target_tracks, n_worlds=None) -> None:
        super().reset(target_tracks=target_tracks, n_worlds=n_worlds)
        cfgs = self._cfgs or [self.cfg] * (n_worlds or 1)
        self._sups = [AdcsSupervisor(c) for c in cfgs]
        self._raw = self._adcs
        self._adcs = self._faded
        self._sample_update = self.update  # the inlined variant would bypass the feed
        self._pes = 0.0
        n = self.n_worlds
        zero = 0.0 if n is None else np.zeros(n)
        self.supervisor_state, self.supervisor_reason = zero, zero
        self.adcs_fade = 1.0 if n is None else np.ones(n)

    def update(self, pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2):
        self._pes = pes_tracks
        i = super().update(pes_tracks, arm_velocity_rad_s, accel_a_m_s2, accel_b_m_s2)
        if self.n_worlds is None:
            self._sups[0].commit(i)
        else:
            for j, s in enumerate(self._sups):
                s.commit(float(i[j]))
        return i

    def _faded(self, accel_a_m_s2, accel_b_m_s2):
        v = self._raw(accel_a_m_s2, accel_b_m_s2)
        # the mode of the sample before (this sample's switch happens after the feed)
        detent = self.mode == MODE_DETENT
        if self.n_worlds is None:
            s = self._sups[0]
            out = s.step(self._pes, accel_a_m_s2, accel_b_m_s2, v, bool(detent))
            self.supervisor_state, self.supervisor_reason = float(s.state), float(s.reason)
            self.adcs_fade = s.fade
            return out
        pes, a, b = self._pes, accel_a_m_s2, accel_b_m_s2
        out = np.array([s.step(float(pes[j]), float(a[j]), float(b[j]), float(v[j]),
                               bool(detent[j])) for j, s in enumerate(self._sups)])
        self.supervisor_state = np.array([float(s.state) for s in self._sups])
        self.supervisor_reason = np.array([float(s.reason) for s in self._sups])
        self.adcs_fade = np.array([s.fade for s in self._sups])
        return out

"""What a video of a run shows and how much it magnifies it.

The physical motions are tiny, so a video exaggerates them by round factors (1, 2 or 5
times a power of ten) it prints on every frame: the HDA's motion relative to the frame
(``Exaggeration.hda``), the heads' offset from the track near the track
(``Exaggeration.head``, saturating smoothly far from it, :func:`visual_pes`), and time
(slow motion). :func:`video_plan` chooses them from the runs and lists the frames'
simulated times. The module docstring of :mod:`adcs_mj.viz.video` explains the choices.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from adcs_mj.errors import OptionError

if TYPE_CHECKING:
    from adcs_mj.simulation.results import SimulationResult
    from adcs_mj.viz.scene3d import _Joints

__all__ = ["Exaggeration", "auto_exaggeration", "auto_slowmo", "check_video", "frame_count",
           "frame_times", "visual_pes", "visual_qpos", "nice_floor", "VideoPlan", "video_plan",
           "DEFAULT_WIDTH", "DEFAULT_HEIGHT", "DEFAULT_FPS", "TARGET_ROTATION_RAD",
           "TARGET_DISPLACEMENT_M", "TARGET_HEAD_OFFSET_M", "TARGET_VIDEO_S"]

DEFAULT_WIDTH = 640
DEFAULT_HEIGHT = 480
DEFAULT_FPS = 30

#: Peak HDA rotation on screen with automatic exaggeration, rad (~6 degrees).
TARGET_ROTATION_RAD = 0.1
#: Largest HDA displacement on screen with automatic exaggeration, m.
TARGET_DISPLACEMENT_M = 4e-3
#: Head offset on screen for the reference PES with automatic exaggeration, m.
TARGET_HEAD_OFFSET_M = 6e-3
#: Largest HDA rotation on screen a chosen exaggeration may give, rad: past a quarter turn
#: the picture no longer shows a small motion magnified (``--exaggerate 1e12`` spun it).
MAX_ROTATION_RAD = math.pi / 2
#: Video length aimed at by the automatic slow motion, s (the result is 2.4-6 s).
TARGET_VIDEO_S = 6.0


def nice_floor(x: float) -> float:
    """The largest of 1, 2, 5 times a power of ten that is <= ``x`` (``x > 0``)."""
    if not (x > 0 and math.isfinite(x)):
        raise ValueError(f"nice_floor needs a finite number > 0, got {x!r}")
    e = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        v = m * 10.0 ** e
        if v <= x * (1 + 1e-12):
            return v
    return 10.0 ** (e - 1) * 5.0


def _nice_ceil(x: float) -> float:
    e = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        v = m * 10.0 ** e
        if v >= x * (1 - 1e-12):
            return v
    return 10.0 ** (e + 1)


def _pes_reference(result: SimulationResult) -> float:
    """The PES the viewer should see clearly: peak after arrival for seeks, else peak."""
    m = result.metrics
    ref = m.get("pes_peak_after_arrival_tracks") if result.scenario.target_tracks else None
    if ref is None:
        ref = float(np.max(np.abs(result.signals["pes_tracks"])))
    return float(ref)


@dataclass(frozen=True)
class Exaggeration:
    """How much the video magnifies what it shows.

    Attributes
    ----------
    hda : float
        G: factor on the HDA's displacement and rotation relative to the frame.
    head : float
        A: factor on the heads' offset from the target track near the track.
    band_tracks : float
        B: PES beyond which the head's exaggeration saturates, tracks.
    """

    hda: float
    head: float
    band_tracks: float




def auto_exaggeration(results: Sequence[SimulationResult], *, exaggerate: float | None = None,
                      head_exaggerate: float | None = None) -> Exaggeration:
    """Factors for a video of ``results`` (one set shared by all, so they compare).

    Parameters
    ----------
    results : sequence of SimulationResult
    exaggerate : float, optional
        G, if the user chose it; default: peak rotation -> :data:`TARGET_ROTATION_RAD`,
        peak displacement <= :data:`TARGET_DISPLACEMENT_M`, rounded down by
        :func:`nice_floor`.
    head_exaggerate : float, optional
        A, if the user chose it; default: the reference PES (peak after arrival for a
        seek) -> :data:`TARGET_HEAD_OFFSET_M` at the heads, rounded down.

    Returns
    -------
    Exaggeration
        ``band_tracks`` is twice the largest reference PES (at least the settle band).
    """
    for name, value in (("exaggerate", exaggerate), ("head_exaggerate", head_exaggerate)):
        if value is not None and not (_is_number(value) and value >= 1):
            raise OptionError(name, value, "a factor >= 1 (1 = true scale)")
    theta = max(float(np.max(np.abs(r.signals["hda_theta_rad"]))) for r in results)
    disp = max(float(np.max(np.hypot(r.signals["hda_x_m"], r.signals["hda_y_m"])))
               for r in results)
    if exaggerate is not None and theta * exaggerate > MAX_ROTATION_RAD:
        raise OptionError("exaggerate", exaggerate, f"at most {MAX_ROTATION_RAD / theta:.3g} "
                          f"for this run: its peak HDA rotation {theta:.3g} rad would turn "
                          f"{theta * exaggerate:.3g} rad on screen (a quarter turn at most)")
    if exaggerate is None:
        cands = [TARGET_ROTATION_RAD / theta if theta > 0 else math.inf,
                 TARGET_DISPLACEMENT_M / disp if disp > 0 else math.inf]
        g = min(cands)
        exaggerate = 1.0 if not math.isfinite(g) or g <= 1 else nice_floor(g)
    ref = max(_pes_reference(r) for r in results)
    settle = max(r.scenario.settle_tracks for r in results)
    if head_exaggerate is None:
        cfg = results[0].config
        if ref > 0:
            per_track_m = _HEAD_RADIUS_M / cfg.servo.tracks_per_rad
            a = TARGET_HEAD_OFFSET_M / (ref * per_track_m)
            head_exaggerate = 1.0 if a <= 1 else nice_floor(a)
        else:
            head_exaggerate = 1.0
    band = max(2.0 * ref, settle)
    return Exaggeration(float(exaggerate), float(head_exaggerate), float(band))


# The heads' distance from the actuator bearing in the shipped model, m (drive.xml:
# site "head" at 65 mm); used only to choose the automatic head factor.
_HEAD_RADIUS_M = 0.065


def auto_slowmo(span_s: float) -> float:
    """Slow-motion factor that plays ``span_s`` of simulated time in 2.4-6 s of video.

    ``nice_floor(TARGET_VIDEO_S / span_s)``, at least 1: 100 for the 40 ms of a
    400-track seek and its settling.
    """
    return max(1.0, nice_floor(TARGET_VIDEO_S / span_s))


@dataclass(frozen=True)
class VideoPlan:
    """What a video of some runs will show, decided before anything is rendered.

    Attributes
    ----------
    span_s : float
        Simulated time replayed, s (the shortest run, or ``duration_s``).
    slowmo : float
        Slow-motion factor.
    fps : float
        Frames per second.
    times_s : ndarray
        Simulated time of every frame, s (see :func:`frame_times`).
    exaggeration : Exaggeration
    """

    span_s: float
    slowmo: float
    fps: float
    times_s: np.ndarray
    exaggeration: Exaggeration

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return len(self.times_s)

    def record(self) -> dict:
        """JSON-able summary (for the CLI)."""
        ex = self.exaggeration
        return {"frames": self.n_frames, "fps": self.fps, "slowmo": self.slowmo,
                "span_ms": self.span_s * 1e3, "video_s": self.n_frames / self.fps,
                "exaggerate": ex.hda, "head_exaggerate": ex.head,
                "head_band_tracks": ex.band_tracks}


def video_plan(results: Sequence[SimulationResult], *, exaggerate: float | None = None,
               head_exaggerate: float | None = None, slowmo: float | None = None,
               fps: float = DEFAULT_FPS, duration_s: float | None = None) -> VideoPlan:
    """Span, slow motion, frame times and exaggeration of a video of ``results``.

    The same choices :func:`render_result` and :func:`render_comparison` make (they
    call this), available without rendering.

    Raises
    ------
    OptionError
        If ``duration_s`` leaves nothing to replay, or a factor is invalid.
    """
    results = list(results)
    if not results:
        raise OptionError("results", [], "at least one SimulationResult")
    _check_timing(fps, slowmo)
    ends = [float(r.signals["time_s"][-1]) for r in results]
    if duration_s is not None and not (_is_number(duration_s) and duration_s > 0):
        raise OptionError("duration_s", duration_s, "a replay time > 0 s")
    span = min(ends) if duration_s is None else min(float(duration_s), min(ends))
    if not span > 0:
        raise OptionError("duration_s", duration_s,
                            "a run of at least two servo samples to replay")
    slowmo = auto_slowmo(span) if slowmo is None else float(slowmo)
    ex = auto_exaggeration(results, exaggerate=exaggerate, head_exaggerate=head_exaggerate)
    return VideoPlan(span, slowmo, float(fps), frame_times(span, slowmo, fps), ex)




def frame_times(span_s: float, slowmo: float, fps: float) -> np.ndarray:
    """Simulated times of the video frames, s.

    Frame ``k`` shows ``t_k = k / (slowmo fps)`` for ``k = 0 .. floor(span_s slowmo fps)``:
    ``floor(span_s * slowmo * fps) + 1`` frames, the last at or before ``span_s``.
    """
    return np.arange(frame_count(span_s, slowmo, fps)) / (slowmo * fps)


def frame_count(span_s: float, slowmo: float, fps: float) -> int:
    """Frames of a video of ``span_s`` simulated seconds (:func:`frame_times`), known
    before any frame is made (the work estimate counts them)."""
    return int(math.floor(span_s * slowmo * fps + 1e-9)) + 1


def visual_pes(pes_tracks: np.ndarray, head: float, band_tracks: float) -> np.ndarray:
    """The PES as the video shows it: ``pes + (A - 1) B tanh(pes / B)``, tracks.

    Equal to ``A * pes`` for ``|pes| << B``; the true PES plus ``+-(A - 1) B`` far away;
    exactly the true PES for ``A = 1``.
    """
    pes = np.asarray(pes_tracks, dtype=float)
    if head == 1.0:
        return pes.copy()
    return pes + (head - 1.0) * band_tracks * np.tanh(pes / band_tracks)




def visual_qpos(result: SimulationResult, t_s: np.ndarray, ex: Exaggeration,
                joints: _Joints) -> np.ndarray:
    """Exaggerated qpos of ``result`` at times ``t_s`` (linear interpolation).

    HDA joints times ``ex.hda``, frame joints zero (seen from the frame), arm hinge
    ``(target + visual_pes(pes)) / K_tpd``.

    Returns
    -------
    ndarray, shape (len(t_s), nq)
    """
    sig = result.signals
    t = sig["time_s"]
    qpos = np.asarray(sig["qpos"], dtype=float)
    out = np.empty((len(t_s), qpos.shape[1]))
    for j in range(qpos.shape[1]):
        out[:, j] = np.interp(t_s, t, qpos[:, j])
    out[:, joints.hda] *= ex.hda
    out[:, joints.frame] = 0.0
    pes = np.interp(t_s, t, sig["pes_tracks"])
    target = float(result.scenario.target_tracks)
    out[:, joints.arm] = (target + visual_pes(pes, ex.head, ex.band_tracks)) \
        / result.config.servo.tracks_per_rad
    return out


#: Largest frame side, pixels (Mesa's offscreen framebuffers reach 8192 at least).
MAX_FRAME_PIXELS = 8192


def _check_size(width, height) -> None:
    # H.264 yuv420p needs even sizes; 150 pixels leave the 3-D view at least 48 over the
    # strip (80) and the time bar (20)
    # at most MAX_FRAME_PIXELS a side: larger, the offscreen framebuffer cannot be made,
    # and the GL error blamed the back-end for a frame size (100000 wide)
    for name, v, least in (("width", width, 64), ("height", height, 150)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < least or v % 2:
            raise OptionError(name, v, f"an even number of pixels >= {least} "
                                "(H.264 yuv420p)")
        if v > MAX_FRAME_PIXELS:
            raise OptionError(name, v, f"an even number of pixels from {least} to "
                                f"{MAX_FRAME_PIXELS} (an offscreen framebuffer's largest "
                                "side; 8K video is 7680 x 4320)")


def _is_number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating)) \
        and math.isfinite(v)


def _check_timing(fps, slowmo) -> None:
    if not (_is_number(fps) and 1 <= fps <= 240):
        raise OptionError("fps", fps, "frames per second between 1 and 240")
    if slowmo is not None and not (_is_number(slowmo) and slowmo > 0):
        raise OptionError("slowmo", slowmo, "a slow-motion factor > 0 (1 = real time)")


def check_video(option: str, value, span_s: float, slowmo: float | None, fps: float,
                *, panels: int = 1, length: tuple[str, float] | None = None) -> int:
    """Refuse a video with more frames than :data:`MAX_VIDEO_S` of playing time holds.

    Parameters
    ----------
    option, value
        The option that sets the frame count (``--slowmo``), named in the refusal.
    span_s : float
        Simulated time replayed, s.
    slowmo : float or None
        Seconds of video per simulated second (``None``: the automatic choice, which
        plays a run of up to a few seconds in 2.4-6 s, and a longer one in real time).
    fps : float
        Frames per second.
    panels : int
        Runs drawn side by side in each frame.
    length : (str, float), optional
        The option that set ``span_s`` (``("--duration", 1e9)``), named instead of
        ``option`` when ``slowmo`` is automatic (the length, then, makes the frames).

    Returns
    -------
    int
        The frames the video will have.

    Raises
    ------
    OptionError
        ``--slowmo = K is not allowed: expected a video that plays at most 10 min ...``.
    """
    from adcs_mj.budget import MAX_VIDEO_S, _human_time

    k = auto_slowmo(span_s) if slowmo is None else float(slowmo)
    frames = frame_count(span_s, k, fps)
    if frames > MAX_VIDEO_S * fps + 1:
        if slowmo is None and length is not None:
            option, value = length
            hint = f"at most ~{MAX_VIDEO_S / k:.3g} s of simulated time fits"
        else:
            hint = f"a slow motion of at most ~{MAX_VIDEO_S / span_s:.3g} fits"
        raise OptionError(
            option, value,
            f"a video that plays at most {_human_time(MAX_VIDEO_S)}: {span_s:.4g} s "
            f"replayed at x{k:g} is {frames:.3g} frames ({_human_time(frames / fps)} at "
            f"{fps:g} fps, {panels} panel(s) each); {hint}")
    return frames

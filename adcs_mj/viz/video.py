"""Headless videos of simulated runs: the drive in 3-D, exaggerated, in slow motion,
over a strip chart of the track position error.

The physical motions are tiny -- during a 400-track seek the HDA turns by about
0.5 mrad on its mounts and moves by 3 um, and one track is 1.9 um at the heads -- so
the video exaggerates them, by factors it prints on every frame:

- **HDA motion x G**: the HDA's displacement and rotation relative to the frame are
  multiplied by ``G``. The frame is drawn at rest: the video is seen from the frame
  (the plate the drive is bolted to), where the mounts' deflection is what matters.
  A faint outline marks the HDA's rest position.
- **head offset x A**: the heads' offset from the target track (the PES) is shown
  ``A`` times larger near the track, and saturates smoothly far from it,

  .. math:: \\text{PES}_{vis} = \\text{PES} + (A - 1)\\, B \\tanh(\\text{PES} / B),

  so that the small ringing after a seek is visible while the seek itself (hundreds
  of tracks) stays on the platter. ``A = 1`` shows the true arm angle. A bright arc on
  the top platter marks the target track; the dot on the heads turns green while the
  PES is inside the settle band. An inset ("at the heads") looks straight down on the
  target track and turns with the HDA, so there the track stands still and the heads
  move off and back onto it; thin lines in it mark where the heads show at +-1 track.
  The MJCF is not edited: these marks are drawn into MuJoCo's scene at render time.
- **slow motion x K**: ``K`` seconds of video per second of simulated time; frames are
  taken from the servo-rate signals (linear interpolation) every ``1 / (K fps)`` s.

With ``exaggerate=None`` (and ``head_exaggerate=None``) the factors are chosen from the
run(s) so that the peak HDA rotation shows as about 0.1 rad (6 degrees, which keeps the
HDA clear of its frame rails), its peak displacement as at most 4 mm, and the PES peak
after arrival as about 6 mm at the heads; each is rounded down to 1, 2 or 5 times a
power of ten so the printed factor is a round number. For the default 400-track seek
that gives HDA x200 and head x2000.

Rendering uses MuJoCo's offscreen renderer on the back-end chosen by
:func:`adcs_mj.viz.gl.select_backend`, with shadows from the key light only at a
1024-pixel shadow map, 2 samples per pixel and no reflections, into an offscreen
buffer of exactly the image's size; the marks drawn into the scene are square bars of a
dozen triangles (a capsule has some two thousand, and the marks used to cost more than
the drive). With Mesa's software rasteriser (llvmpipe) on two cores a 640 x 480
side-by-side frame costs about 135 ms of CPU (it was 175 ms with capsule marks), nearly
all of it MuJoCo's three shadowed passes; the PES strip and text take about 6 ms and
libx264 about 11 ms in its own process. ``adcs-mj bench`` reports these figures
(``render_frame_ms`` and its parts). Videos are H.264 (libx264, yuv420p) MP4, written
atomically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_mj.errors import OptionError
from adcs_mj.progress import Progress
from adcs_mj.simulation.results import SimulationResult, atomic_write

__all__ = [
    "DEFAULT_WIDTH",
    "DEFAULT_HEIGHT",
    "DEFAULT_FPS",
    "Exaggeration",
    "auto_exaggeration",
    "auto_slowmo",
    "frame_count",
    "frame_times",
    "visual_pes",
    "visual_qpos",
    "render_result",
    "render_comparison",
    "render_still",
    "nice_floor",
    "VideoPlan",
    "video_plan",
    "read_video",
    "TARGET_ROTATION_RAD",
    "TARGET_DISPLACEMENT_M",
    "TARGET_HEAD_OFFSET_M",
    "TARGET_VIDEO_S",
]

DEFAULT_WIDTH = 640
DEFAULT_HEIGHT = 480
DEFAULT_FPS = 30

#: Peak HDA rotation on screen with automatic exaggeration, rad (~6 degrees).
TARGET_ROTATION_RAD = 0.1
#: Largest HDA displacement on screen with automatic exaggeration, m.
TARGET_DISPLACEMENT_M = 4e-3
#: Head offset on screen for the reference PES with automatic exaggeration, m.
TARGET_HEAD_OFFSET_M = 6e-3
#: Video length aimed at by the automatic slow motion, s (the result is 2.4-6 s).
TARGET_VIDEO_S = 6.0

# Colours (RGB) of the runs in the strip and their panel labels, in order.
_RUN_COLOURS = ((255, 120, 70), (70, 200, 255), (190, 140, 255), (140, 230, 120))
_BG = (22, 24, 28)
_FG = (225, 228, 232)
_GRID = (60, 64, 72)
_BAND = (40, 90, 55)
#: Text drawn over the 3D views: outlined so that it reads on any background.
_OUTLINE = {"stroke_width": 2, "stroke_fill": (0, 0, 0)}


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


def _pes_reference(result: SimulationResult) -> float:
    """The PES the viewer should see clearly: peak after arrival for seeks, else peak."""
    m = result.metrics
    ref = m.get("pes_peak_after_arrival_tracks") if result.scenario.target_tracks else None
    if ref is None:
        ref = float(np.max(np.abs(result.signals["pes_tracks"])))
    return float(ref)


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


def read_video(path) -> tuple[np.ndarray, float]:
    """Decode a video into RGB frames (n, height, width, 3), uint8, and its frame rate.

    Uses imageio-ffmpeg's reader, which works with any ffmpeg. ``mediapy.read_video``
    reads the videos too (it passes ``-vsync``, which the ffmpeg 9 of imageio-ffmpeg 0.8
    rejects, hence the bound ``imageio-ffmpeg<0.8``).
    """
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen]
    return np.stack(frames) if frames else np.empty((0, h, w, 3), np.uint8), float(meta["fps"])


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


class _Joints:
    """qpos addresses of the joints the video moves (frame ones only when mounted)."""

    def __init__(self, model):
        import mujoco

        def adr(name):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            return None if j < 0 else int(model.jnt_qposadr[j])

        self.hda = [adr(n) for n in ("hda_x", "hda_y", "hda_theta")]
        self.arm = adr("arm_hinge")
        self.frame = [a for a in (adr(n) for n in ("frame_x", "frame_y", "frame_theta"))
                      if a is not None]
        if None in self.hda or self.arm is None:
            raise ValueError("the drive model lacks the joints hda_x, hda_y, hda_theta, "
                             "arm_hinge that the video moves")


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


# --------------------------------------------------------------------------- drawing
def _fonts(size_px: int):
    from PIL import ImageFont

    try:
        import matplotlib

        ttf = Path(matplotlib.get_data_path()) / "fonts" / "ttf"
        return (ImageFont.truetype(str(ttf / "DejaVuSans.ttf"), size_px),
                ImageFont.truetype(str(ttf / "DejaVuSans-Bold.ttf"), size_px))
    except (ImportError, OSError):
        f = ImageFont.load_default(size_px)
        return f, f


def _fit(font, width_px: float, texts: Sequence[str]) -> str:
    """The first of ``texts`` that fits in ``width_px`` with ``font`` (else the last)."""
    for text in texts:
        if font.getlength(text) <= width_px:
            return text
    return texts[-1]


def _fmt_factor(x: float) -> str:
    return f"{x:.0f}" if x >= 10 or x == int(x) else f"{x:.3g}"


class _Strip:
    """The strip chart under the 3-D view: PES so far of every run, settle band, cursor."""

    def __init__(self, width: int, height: int, results, span_s: float, font, bold):
        from PIL import Image, ImageDraw

        self.w, self.h = width, height
        self.font, self.bold = font, bold
        self.left, self.right, self.top, self.bottom = 48, 10, 20, 20
        self.x0, self.x1 = self.left, width - self.right
        self.y0, self.y1 = self.top, height - self.bottom
        self.span_ms = span_s * 1e3
        ref = max(_pes_reference(r) for r in results)
        self.settle = max(r.scenario.settle_tracks for r in results)
        self.ylim = _nice_ceil(max(1.15 * ref, 2.0 * self.settle))
        self.traces = []
        for r in results:
            t_ms = r.signals["time_s"] * 1e3
            keep = t_ms <= self.span_ms + 1e-9
            px = self._x(t_ms[keep])
            py = self._y(np.clip(r.signals["pes_tracks"][keep], -self.ylim, self.ylim))
            self.traces.append((t_ms[keep], np.column_stack([px, py])))

        img = Image.new("RGB", (width, height), _BG)
        d = ImageDraw.Draw(img)
        ytop, ybot = self._y(np.array([self.settle, -self.settle]))
        d.rectangle([self.x0, ytop, self.x1, ybot], fill=_BAND)
        draw_strip_axes(d, self, font)
        lim, band = f"\u00b1{self.ylim:g}", f"\u00b1{self.settle:g}"
        title = _fit(font, self.x1 - self.x0, [
            f"track position error (PES) in tracks vs time in ms; clipped at {lim}, "
            f"green band: settle {band}",
            f"PES (tracks) vs time (ms), clipped at {lim}; band: settle {band}",
            f"PES, tracks, vs ms; band {band}"])
        d.text((self.x0, 3), title, font=font, fill=_FG)
        self.background = img

    def _x(self, t_ms):
        return self.x0 + (self.x1 - self.x0) * np.asarray(t_ms) / self.span_ms

    def _y(self, pes):
        mid = 0.5 * (self.y0 + self.y1)
        return mid - (self.y1 - self.y0) / (2 * self.ylim) * np.asarray(pes)

    def draw(self, t_s: float):
        """The strip at simulated time ``t_s`` (a PIL image)."""
        from PIL import ImageDraw

        img = self.background.copy()
        d = ImageDraw.Draw(img)
        t_ms = t_s * 1e3
        for i, (tt, pts) in enumerate(self.traces):
            n = int(np.searchsorted(tt, t_ms, side="right"))
            if n >= 2:
                d.line([tuple(p) for p in pts[:n].tolist()],
                       fill=_RUN_COLOURS[i % len(_RUN_COLOURS)], width=2)
        x = float(self._x(np.array([t_ms]))[0])
        d.line([(x, self.y0), (x, self.y1)], fill=(240, 240, 240), width=1)
        return img


# Half-width of a mark's bar per the radius it is drawn with (see _Scene3D._segment).
_MARK_WIDTH = 0.8


def head_colour(on_track: bool) -> tuple:
    """RGBA of the head's mark: green on track, red off it (beyond the write fault)."""
    return (0.2, 1.0, 0.3, 1.0) if on_track else (1.0, 0.25, 0.2, 1.0)


def add_sphere(mj, scn, pos, radius: float, rgba) -> None:
    """A marker sphere (radius, m) added to an ``mjvScene``, if it has room."""
    if scn.ngeom >= scn.maxgeom:
        return
    mj.mjv_initGeom(scn.geoms[scn.ngeom], mj.mjtGeom.mjGEOM_SPHERE,
                    np.array([radius, 0, 0]), np.asarray(pos, dtype=float),
                    np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    scn.ngeom += 1


def pose_scene(mj, m, d, renderer, camera, qpos) -> None:
    """Put ``d`` at ``qpos`` (positions only: kinematics, camera and lights) and update
    ``renderer``'s scene from it through ``camera``."""
    d.qpos[:] = qpos
    mj.mj_kinematics(m, d)
    mj.mj_camlight(m, d)
    renderer.update_scene(d, camera=camera)


class _Scene3D:
    """One model, two renderers (the drive, and an inset at the heads), extra marks.

    The inset looks straight down at the target track under the heads and turns with
    the HDA, so the track stays put in it and the heads' offset from the track -- the
    PES -- is what moves.
    """

    def __init__(self, result: SimulationResult, width: int, height: int, camera,
                 ex: Exaggeration):
        import mujoco

        from adcs_mj.physics.model import build_model
        from adcs_mj.viz.gl import make_renderer, select_backend

        select_backend()
        self.mj = mujoco
        m = build_model(result.config, frame=result.scenario.frame)
        # Faster, nearly identical look: shadows from the key light only, a smaller
        # shadow map, fewer samples, no reflections (the cost is in the shadow maps).
        m.vis.quality.shadowsize = 1024
        m.vis.quality.offsamples = 2
        if m.nlight > 1:
            m.light_castshadow[1:] = 0
        self.model = m
        self.data = mujoco.MjData(m)
        self.joints = _Joints(m)
        self._ex = ex
        self.width, self.height = width, height
        self.portrait = width / height < 1.15
        # inset side, pixels (even); none when the view is too small to hold one
        side = max(40, 2 * round(0.17 * min(width, height)))
        self.inset = side if side + 12 <= min(width, height) else 0
        x0 = 6 if self.portrait else width - side - 6
        self.inset_origin = (x0, height - side - 6)
        self.renderer = self.inset_renderer = None
        try:
            self.renderer = make_renderer(m, height, width)
            if self.inset:
                self.inset_renderer = make_renderer(m, self.inset, self.inset)
        except BaseException:
            self.close()
            raise
        self.camera = self._camera(camera, width / height)
        self.inset_camera = mujoco.MjvCamera()
        self.inset_camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.inset_camera.elevation = -89.0
        self._geometry(result)
        self._inset_buf = np.empty((self.inset, self.inset, 3), np.uint8)

    def close(self) -> None:
        for r in (self.renderer, self.inset_renderer):
            if r is not None:
                r.close()
        self.renderer = self.inset_renderer = None

    def _camera(self, camera, aspect: float):
        mj = self.mj
        if isinstance(camera, mj.MjvCamera):
            return camera
        if camera not in (None, "auto"):
            if mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_CAMERA, camera) < 0:
                names = [self.model.camera(i).name for i in range(self.model.ncam)]
                raise OptionError("camera", camera, f"'auto' or one of {names}")
            return camera
        # Free camera over the drive, tilted a little for depth, framing the frame
        # rails (+-0.093 m x +-0.12 m) with a margin; the long axis along the longer side.
        cam = mj.MjvCamera()
        cam.type = mj.mjtCamera.mjCAMERA_FREE
        cam.elevation = -72.0
        cam.azimuth = 90.0 if self.portrait else 0.0
        cam.lookat[:] = (0.0, 0.012, 0.0) if self.portrait else (0.012, 0.0, 0.0)
        half_w, half_h = (0.105, 0.135) if self.portrait else (0.135, 0.105)
        tan = math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        cam.distance = 1.05 * max(half_h / tan, half_w / (tan * aspect)) + 0.02
        return cam

    def _geometry(self, result) -> None:
        """Track arc, head mark and rest outline in the HDA's frame, from the model."""
        mj, m = self.mj, self.model
        hda = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "hda")
        arm = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "arm")
        head = mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, "head")
        self.hda_body, self.head_site = hda, head
        # the platter: the hda body's widest cylinder; the top one is the highest
        cyl = [g for g in range(m.ngeom) if m.geom_bodyid[g] == hda
               and m.geom_type[g] == mj.mjtGeom.mjGEOM_CYLINDER]
        rmax = max(m.geom_size[g][0] for g in cyl)
        top = max((g for g in cyl if m.geom_size[g][0] >= rmax - 1e-9),
                  key=lambda g: m.geom_pos[g][2])
        centre = m.geom_pos[top][:2].copy()
        z = m.geom_pos[top][2] + m.geom_size[top][1] + 2e-4
        # the target track: the circle about the spindle through the heads on target
        # (arm hinge at target / K_tpd)
        phi = result.scenario.target_tracks / result.config.servo.tracks_per_rad
        c, s = math.cos(phi), math.sin(phi)
        hx, hy = m.site_pos[head][:2]
        head_on = m.body_pos[arm][:2] + np.array([c * hx - s * hy, s * hx + c * hy])
        rel = head_on - centre
        radius, ang = float(np.hypot(*rel)), float(np.arctan2(rel[1], rel[0]))
        def arc(r, zz, half_rad, n):
            # chords of 0.1 rad or less: sag < 0.06 mm on a 49 mm track
            aa = ang + np.linspace(-half_rad, half_rad, n + 1)
            return np.column_stack([centre[0] + r * np.cos(aa), centre[1] + r * np.sin(aa),
                                    np.full(aa.size, zz)])

        # drawn on the platter in the drive view; above the arm in the inset (which looks
        # straight down, so nothing floats visibly and the arm hides nothing)
        self.head_mark_z = z + 2.0e-3
        zi = m.body_pos[arm][2] + max(
            m.geom_pos[g][2] + m.geom_size[g][2] for g in range(m.ngeom)
            if m.geom_bodyid[g] == arm) + 1e-3
        self.arc_local = arc(radius, z, 0.6, 12)
        self.inset_arcs = [arc(radius, zi, 0.27, 6)]
        # faint arcs where the heads are shown at PES = +-1 track
        ex = self._ex
        for pes in (-1.0, 1.0):
            p = phi + float(visual_pes(np.array([pes]), ex.head, ex.band_tracks)[0]) \
                / result.config.servo.tracks_per_rad
            c, s = math.cos(p), math.sin(p)
            hp = m.body_pos[arm][:2] + np.array([c * hx - s * hy, s * hx + c * hy])
            self.inset_arcs.append(arc(float(np.hypot(*(hp - centre))), zi, 0.27, 6))
        self.target_local = np.array([head_on[0], head_on[1], z])
        self.track_angle = ang  # direction spindle -> heads, rad (HDA frame)
        self.inset_mark_z = zi + 1e-3
        # the HDA casting's rest outline (its widest box), at the top of its walls
        boxes = [g for g in range(m.ngeom) if m.geom_bodyid[g] == hda
                 and m.geom_type[g] == mj.mjtGeom.mjGEOM_BOX]
        base = max(boxes, key=lambda g: m.geom_size[g][0] * m.geom_size[g][1])
        sx, sy = m.geom_size[base][:2]
        walls = [g for g in boxes
                 if m.geom_size[g][0] >= 0.9 * sx or m.geom_size[g][1] >= 0.9 * sy]
        zt = max(m.geom_pos[g][2] + m.geom_size[g][2] for g in walls) + 5e-4
        px, py = m.geom_pos[base][:2]
        self.rest_outline = np.array([[px - sx, py - sy, zt], [px + sx, py - sy, zt],
                                      [px + sx, py + sy, zt], [px - sx, py + sy, zt],
                                      [px - sx, py - sy, zt]])
        # inset field of view: the saturated head offset fits, with a margin
        self.inset_half_m = 0.012

    def _segment(self, scn, p0, p1, radius, rgba) -> None:
        """A mark from ``p0`` to ``p1``: a square bar, ``1.6 radius`` wide, ends overlapping.

        A box has 12 triangles; the capsule drawn here before had about two thousand
        (two hemispheres at the model's 28 slices), in each of the three passes of a
        shadowed render, and the marks cost more than the drive. The bars are 1-3 pixels
        wide on screen, where the capsule's lit core is what one sees: 0.8 of its
        diameter, which this width matches (mean pixel change 0.4 of 255).
        """
        mj = self.mj
        if scn.ngeom >= scn.maxgeom:
            return
        p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        axis = p1 - p0
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            return
        z = axis / length
        x = np.cross((0.0, 0.0, 1.0), z)  # a horizontal side, so the top face looks up
        nx = float(np.linalg.norm(x))
        x = x / nx if nx > 1e-9 else np.array([1.0, 0.0, 0.0])
        half = _MARK_WIDTH * radius
        mj.mjv_initGeom(scn.geoms[scn.ngeom], mj.mjtGeom.mjGEOM_BOX,
                        np.array([half, half, 0.5 * length + half]), 0.5 * (p0 + p1),
                        np.column_stack([x, np.cross(z, x), z]).ravel(),
                        np.asarray(rgba, dtype=np.float32))
        scn.ngeom += 1

    def _sphere(self, scn, pos, radius, rgba) -> None:
        add_sphere(self.mj, scn, pos, radius, rgba)

    def _polyline(self, scn, pts, radius, rgba) -> None:
        for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
            self._segment(scn, p0, p1, radius, rgba)

    def _marks(self, scn, on_track: bool, inset: bool) -> None:
        d = self.data
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        hp = d.site_xpos[self.head_site].copy()
        colour = head_colour(on_track)
        if inset:
            track, *ones = self.inset_arcs
            for one in ones:
                self._polyline(scn, one @ mat.T + pos, 1.2e-4, (1.0, 1.0, 1.0, 0.5))
            self._polyline(scn, track @ mat.T + pos, 2.5e-4, (0.2, 1.0, 1.0, 1.0))
            hp[2] = pos[2] + self.inset_mark_z
            self._sphere(scn, hp, 8e-4, colour)
            return
        self._polyline(scn, self.arc_local @ mat.T + pos, 6e-4, (0.2, 1.0, 1.0, 1.0))
        self._polyline(scn, self.rest_outline, 6e-4, (1.0, 1.0, 1.0, 0.45))
        hp[2] = pos[2] + self.head_mark_z
        self._sphere(scn, hp, 2.2e-3, colour)

    def render(self, qpos: np.ndarray, on_track: bool, out: np.ndarray) -> np.ndarray:
        """Render the drive at ``qpos`` into ``out`` (height, width, 3), inset included."""
        mj, m, d = self.mj, self.model, self.data
        r = self.renderer
        pose_scene(mj, m, d, r, self.camera, qpos)
        r.scene.flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        self._marks(r.scene, on_track, False)
        r.render(out=out)
        if not self.inset:
            return out

        # inset: straight down on the target track, turning with the HDA
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        cam = self.inset_camera
        cam.lookat[:] = mat @ self.target_local + pos
        hda_angle = math.atan2(mat[1, 0], mat[0, 0])
        cam.azimuth = math.degrees(self.track_angle + hda_angle)
        tan = math.tan(math.radians(m.vis.global_.fovy) / 2)
        cam.distance = self.inset_half_m / tan
        ri = self.inset_renderer
        ri.update_scene(d, camera=cam)
        ri.scene.flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        ri.scene.flags[mj.mjtRndFlag.mjRND_SHADOW] = 0
        self._marks(ri.scene, on_track, True)
        ri.render(out=self._inset_buf)
        k, b = self.inset, 2
        x0, y0 = self.inset_origin
        out[y0 - b:y0 + k + b, x0 - b:x0 + k + b] = (235, 235, 235)
        out[y0:y0 + k, x0:x0 + k] = self._inset_buf
        return out


def _default_permissions(path) -> None:
    # the temporary file of atomic_write is private (0600); a video is for sharing
    import os

    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def _ensure_ffmpeg() -> str:
    """The ffmpeg videos are encoded with: ``ffmpeg`` on the PATH, else imageio-ffmpeg's.

    mediapy is pointed at the same binary, so ``mediapy.read_video`` reads the videos in
    this process without an ``ffmpeg`` on the PATH.
    """
    import shutil

    import mediapy

    exe = shutil.which("ffmpeg")
    if exe is None:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
        mediapy.set_ffmpeg(exe)
    return exe


class _Encoder:
    """RGB frames piped to ffmpeg: H.264 (libx264, yuv420p, CRF 20) in an MP4.

    The same ffmpeg arguments as ``mediapy.VideoWriter(codec="libx264",
    encoded_format="yuv420p", crf=20)``, which wrote the videos before, with two
    differences that make an interrupt clean: ffmpeg runs in its own session, so a
    Ctrl-C in the terminal reaches only Python (which then stops ffmpeg, and the
    caller's :func:`atomic_write` removes the partial file) instead of killing ffmpeg
    under a writer that then raises a second error; and a failure of ffmpeg is one
    ``RuntimeError`` with ffmpeg's last line.
    """

    def __init__(self, path, width: int, height: int, fps: float):
        import subprocess
        import tempfile

        self.path = str(path)
        self._log = tempfile.TemporaryFile()
        cmd = [_ensure_ffmpeg(), "-v", "error", "-nostdin", "-f", "rawvideo",
               "-vcodec", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
               "-r", f"{fps}", "-i", "-", "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p",
               "-vb", "0", "-crf", "20", "-f", "mp4", "-y", self.path]
        self._shape = (height, width, 3)
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                      stderr=self._log, start_new_session=True)

    def __enter__(self) -> _Encoder:
        return self

    def add(self, frame: np.ndarray) -> None:
        """Append one frame, shape (height, width, 3), uint8."""
        if frame.shape != self._shape or frame.dtype != np.uint8:
            raise ValueError(f"a frame must be {self._shape} uint8, got {frame.shape} "
                             f"{frame.dtype}")
        try:
            self._proc.stdin.write(memoryview(np.ascontiguousarray(frame)).cast("B"))
        except BrokenPipeError:
            self._proc.wait()
            raise RuntimeError(self._failure()) from None

    def _failure(self) -> str:
        self._log.seek(0)
        lines = [ln.strip() for ln in self._log.read().decode("utf-8", "replace").splitlines()
                 if ln.strip()]
        why = lines[-1] if lines else f"exit status {self._proc.returncode}"
        return f"ffmpeg could not write {self.path}: {why}"

    def __exit__(self, exc_type, exc, tb) -> None:
        proc = self._proc
        try:
            if exc_type is not None:  # interrupted or failed: stop ffmpeg, say nothing more
                proc.kill()
                proc.wait()
                return
            try:
                proc.stdin.close()
            except BrokenPipeError:
                pass
            if proc.wait() != 0:
                raise RuntimeError(self._failure())
        finally:
            if proc.poll() is None:  # an interrupt during the final wait
                proc.kill()
                proc.wait()
            self._log.close()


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


def _default_label(result: SimulationResult) -> str:
    ol = result.scenario.open_loop
    if ol is not None:
        return f"open-loop seek current \u00b1{ol.amp_a:g} A, {ol.seek_s * 1e3:g} ms"
    if result.gain == 0:
        return "without ADCS (L = 0)"
    lopt = result.config.l_opt
    g = "L_opt" if abs(result.gain - lopt) <= 1e-12 * lopt else f"{result.gain / lopt:.3g} L_opt"
    filt = "" if result.filter == "none" else f", {result.filter}"
    return f"with ADCS (L = {g}{filt})"


class _Composer:
    """Everything one video needs: the runs, their factors, the renderers, the strip."""

    def __init__(self, results: Sequence[SimulationResult], labels: Sequence[str], *,
                 exaggerate, head_exaggerate, slowmo, width, height, fps, camera,
                 duration_s):
        if not results:
            raise OptionError("results", [], "at least one SimulationResult")
        if len(results) != len(labels):
            raise OptionError("labels", list(labels),
                                f"{len(results)} labels, one per result")
        _check_size(width, height)
        plan = video_plan(results, exaggerate=exaggerate, head_exaggerate=head_exaggerate,
                          slowmo=slowmo, fps=fps, duration_s=duration_s)
        self.results, self.labels = list(results), list(labels)
        self.width, self.height, self.fps = width, height, fps
        self.span_s, self.slowmo, self.ex = plan.span_s, plan.slowmo, plan.exaggeration
        self.t_frames = plan.times_s

        n = len(results)
        font_px = max(10, round(height / 40))
        self.font, self.bold = _fonts(font_px)
        self.big, self.big_bold = _fonts(round(font_px * 1.25))
        self.small = _fonts(max(8, round(font_px * 0.8)))[0]
        self.info_h = font_px + 10
        strip_h = max(80, round(height * 0.25))
        self.view_h = height - self.info_h - strip_h
        assert self.view_h >= 48, self.view_h  # guaranteed by _check_size
        self.xs = [round(i * width / n) for i in range(n + 1)]
        self.scenes: dict[int, _Scene3D] = {}
        try:
            for i, r in enumerate(results):
                w = self.xs[i + 1] - self.xs[i]
                if w not in self.scenes:  # one renderer per panel size (same drive model)
                    self.scenes[w] = _Scene3D(r, w, self.view_h, camera, self.ex)
        except BaseException:
            self.close()
            raise
        self.bufs = {w: np.empty((self.view_h, w, 3), np.uint8) for w in self.scenes}
        self.strip = _Strip(width, strip_h, results, self.span_s, self.font, self.bold)
        self.settle_ms = [r.metrics.get("settle_ms") for r in results]
        g, a, k = (f"\u00d7{_fmt_factor(v)}" for v in (self.ex.hda, self.ex.head, self.slowmo))
        self.factors = f"HDA motion {g}, head offset from track {a}, slow motion {k}"
        room = width - 28 - self.bold.getlength("t = 000.00 ms")
        self.factors_short = _fit(self.font, room, [
            f"HDA motion {g}   head offset from track {a}   slow motion {k}",
            f"HDA {g} \u00b7 head offset {a} \u00b7 slow motion {k}",
            f"HDA {g} \u00b7 head {a} \u00b7 slow {k}"])

    def close(self) -> None:
        for sc in self.scenes.values():
            sc.close()
        self.scenes = {}

    def frame(self, t_s: float, timings: dict | None = None) -> np.ndarray:
        """The video frame at simulated time ``t_s``, shape (height, width, 3), uint8.

        With ``timings``, adds the seconds spent in MuJoCo's 3-D renders to
        ``timings["scene_s"]`` (for :func:`adcs_mj.scale.bench.render_frame_bench`).
        """
        import time

        from PIL import Image, ImageDraw

        img = Image.new("RGB", (self.width, self.height), _BG)
        pes = []
        scene_s = 0.0
        for i, r in enumerate(self.results):
            w = self.xs[i + 1] - self.xs[i]
            sc = self.scenes[w]
            q = visual_qpos(r, np.array([t_s]), self.ex, sc.joints)[0]
            p = float(np.interp(t_s, r.signals["time_s"], r.signals["pes_tracks"]))
            pes.append(p)
            on = abs(p) < r.scenario.settle_tracks
            t0 = time.perf_counter()
            view = sc.render(q, on, self.bufs[w])
            scene_s += time.perf_counter() - t0
            img.paste(Image.fromarray(view), (self.xs[i], 0))
        if timings is not None:
            timings["scene_s"] = timings.get("scene_s", 0.0) + scene_s
        img.paste(self.strip.draw(t_s), (0, self.view_h + self.info_h))
        d = ImageDraw.Draw(img)
        draw_panel_labels(d, self.xs, self.labels[:len(self.results)], self.view_h,
                          self.big_bold)
        for i in range(len(self.results)):
            x = self.xs[i] + 6
            st = self.settle_ms[i]
            if st is not None and t_s * 1e3 >= st:
                note = f"settled at {st:.1f} ms"
            else:
                note = f"PES {pes[i]:+.3f} tracks" if abs(pes[i]) < 10 else \
                    f"PES {pes[i]:+.0f} tracks"
            d.text((x, 8 + self.big.size), note, font=self.font, fill=_FG, **_OUTLINE)
            sc = self.scenes[self.xs[i + 1] - self.xs[i]]
            ix, iy = sc.inset_origin
            if sc.inset and self.small.getlength("thin lines: \u00b11 track") <= sc.inset - 6:
                d.text((self.xs[i] + ix + 3, iy + 1), "at the heads", font=self.small,
                       fill=(20, 20, 20))
                d.text((self.xs[i] + ix + 3, iy + sc.inset - 1),
                       "thin lines: \u00b11 track", font=self.small, fill=(20, 20, 20),
                       anchor="ld")
        draw_footer(d, t_s, self.width, self.view_h + self.info_h // 2, self.bold, self.font,
                    self.factors_short)
        return np.asarray(img)

    def write(self, out_path: Path, quiet: bool) -> Path:
        """Encode every frame to ``out_path`` (H.264 MP4, atomically)."""
        return encode_frames(out_path, self.frame, self.t_frames, self.width, self.height,
                             self.fps, self.factors, quiet)


def encode_frames(out_path: Path, frame, t_frames, width: int, height: int, fps: float,
                  factors: str, quiet: bool) -> Path:
    """Encode ``frame(t)`` for every ``t`` in ``t_frames`` (s) to ``out_path`` (H.264 MP4,
    written atomically), with progress on stderr unless ``quiet``.

    Parameters
    ----------
    out_path : Path
    frame : callable
        ``frame(t_s) -> (height, width, 3) uint8`` image.
    t_frames : array_like
        Simulated time of each frame, s.
    width, height : int
        Pixels.
    fps : float
        Frames per second of the video.
    factors : str
        The motion magnifications, for the progress line.
    quiet : bool
    """
    progress = Progress("render", total=len(t_frames), quiet=quiet, min_interval_s=3.0)
    progress.log(f"{len(t_frames)} frames of {width}x{height} at {fps:g} fps ({factors}) "
                 f"-> {out_path}")

    def write(tmp):
        with _Encoder(tmp, width, height, fps) as encoder:
            for t in t_frames:
                encoder.add(frame(float(t)))
                progress.advance()
        _default_permissions(tmp)

    atomic_write(out_path, write)
    progress.finish()
    return out_path



def draw_strip_axes(d, strip, font) -> None:
    """A PES strip's track grid with its labels, its time ticks (ms) and its frame.

    ``strip`` has the plot box ``x0, x1, y0, y1`` (px), the track range ``ylim``, the
    time span ``span_ms`` and the maps ``_x(t_ms)``, ``_y(tracks)`` to pixels.
    """
    for v in (-strip.ylim, -strip.ylim / 2, 0.0, strip.ylim / 2, strip.ylim):
        y = float(strip._y(np.array([v]))[0])
        d.line([(strip.x0, y), (strip.x1, y)], fill=_GRID if v else (95, 100, 110), width=1)
        d.text((strip.x0 - 4, y), f"{v:g}", font=font, fill=_FG, anchor="rm")
    step = _nice_ceil(strip.span_ms / 8)
    for v in np.arange(0.0, strip.span_ms + 1e-9, step):
        x = float(strip._x(np.array([v]))[0])
        d.line([(x, strip.y1), (x, strip.y1 + 3)], fill=_FG)
        d.text((x, strip.y1 + 4), f"{v:g}", font=font, fill=_FG, anchor="mt")
    d.rectangle([strip.x0, strip.y0, strip.x1, strip.y1], outline=(110, 115, 125))


def draw_panel_labels(d, xs, labels, view_h: int, font) -> None:
    """Each side-by-side panel's run label (top left, in its run's colour), and a divider
    before every panel but the first; ``xs`` are the panels' left edges, px."""
    for i, label in enumerate(labels):
        if i:
            d.line([(xs[i], 0), (xs[i], view_h)], fill=_BG, width=2)
        d.text((xs[i] + 6, 4), label, font=font, fill=_RUN_COLOURS[i % len(_RUN_COLOURS)],
               **_OUTLINE)


def draw_footer(d, t_s: float, width: int, y: float, bold, font, factors: str) -> None:
    """The info bar's line: the simulated time (left, ms) and the motion factors (right)."""
    d.text((8, y), f"t = {t_s * 1e3:6.2f} ms", font=bold, fill=_FG, anchor="lm")
    d.text((width - 8, y), factors, font=font, fill=_FG, anchor="rm")

def _mp4_path(out_path) -> Path:
    out_path = Path(out_path)
    if out_path.suffix.lower() != ".mp4":
        raise OptionError("out_path", str(out_path), "a file name ending in .mp4")
    return out_path


def _render(results, labels, out_path, *, quiet, **options) -> Path:
    out_path = _mp4_path(out_path)
    comp = _Composer(results, labels, **options)
    try:
        path = comp.write(out_path, quiet)
        _write_sidecar(path, results, comp)
        return path
    finally:
        comp.close()


def _write_sidecar(video: Path, results, comp) -> Path:
    """``<video>.json`` beside the video: every run's configuration, seed, metrics and
    package versions, and the exaggeration and slow-motion factors the video shows."""
    from adcs_mj.jsonio import strict_json

    record = {
        "video": video.name,
        "labels": list(comp.labels),
        "factors": comp.factors,
        "fps": comp.fps,
        "size": [comp.width, comp.height],
        "runs": [res.record() for res in results],
    }
    path = video.with_suffix(".json")

    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(strict_json(record, indent=1) + "\n")

    return atomic_write(path, write)


def render_still(results: Sequence[SimulationResult], out_path, *, t_s: float,
                 labels: Sequence[str] | None = None, exaggerate: float | None = None,
                 head_exaggerate: float | None = None, width: int = DEFAULT_WIDTH,
                 height: int = DEFAULT_HEIGHT, camera="auto") -> Path:
    """One frame of the (side-by-side) video at simulated time ``t_s``, as a PNG.

    Same picture as :func:`render_comparison` (or :func:`render_result` for one run)
    would show at ``t_s``; for README stills and reports.

    Returns
    -------
    Path
    """
    from PIL import Image

    results = list(results)
    labels = [_default_label(r) for r in results] if labels is None else list(labels)
    out_path = Path(out_path)
    comp = _Composer(results, labels, exaggerate=exaggerate,
                     head_exaggerate=head_exaggerate, slowmo=None, width=width,
                     height=height, fps=DEFAULT_FPS, camera=camera, duration_s=None)
    try:
        img = Image.fromarray(comp.frame(float(t_s)))
    finally:
        comp.close()
    def write(tmp):
        img.save(tmp, format="PNG", optimize=True)
        _default_permissions(tmp)

    return atomic_write(out_path, write)


def render_result(result: SimulationResult, out_path, *, exaggerate: float | None = None,
                  head_exaggerate: float | None = None, slowmo: float | None = None,
                  width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT,
                  fps: float = DEFAULT_FPS, camera="auto", label: str | None = None,
                  duration_s: float | None = None, quiet: bool = False) -> Path:
    """Replay one simulated run as an H.264 MP4 with its PES strip.

    Parameters
    ----------
    result : SimulationResult
        The run; ``signals["qpos"]`` is replayed in the model rebuilt from
        ``result.config`` and ``result.scenario.frame``.
    out_path : str or Path
        ``.mp4`` file; written atomically, parent directories created.
    exaggerate : float, optional
        G, factor on the HDA's motion relative to the frame (>= 1; default automatic,
        see :func:`auto_exaggeration`).
    head_exaggerate : float, optional
        A, factor on the heads' offset from the target track (default automatic).
    slowmo : float, optional
        Seconds of video per simulated second (default :func:`auto_slowmo`).
    width, height : int
        Frame size, pixels (even).
    fps : float
        Frames per second of the video.
    camera : "auto", str or mujoco.MjvCamera
        ``"auto"``: a free camera framing the drive; else a camera of ``scene.xml``
        (``"top"``, ``"perspective"``, ``"closeup"``).
    label : str, optional
        Shown at the top left (default from the gain: "with ADCS (L = L_opt)", ...).
    duration_s : float, optional
        Replay only the first ``duration_s`` of the run, s.
    quiet : bool
        No progress on stderr.

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    OptionError
        For a bad option (named in the message).
    RenderBackendError
        If no headless OpenGL back-end works (see :func:`adcs_mj.viz.gl.select_backend`).
    """
    return _render([result], [label or _default_label(result)], out_path,
                   exaggerate=exaggerate, head_exaggerate=head_exaggerate, slowmo=slowmo,
                   width=width, height=height, fps=fps, camera=camera, quiet=quiet,
                   duration_s=duration_s)


def render_comparison(results: Sequence[SimulationResult], labels: Sequence[str] | None,
                      out_path, *, exaggerate: float | None = None,
                      head_exaggerate: float | None = None, slowmo: float | None = None,
                      width: int = DEFAULT_WIDTH, height: int = DEFAULT_HEIGHT,
                      fps: float = DEFAULT_FPS, camera="auto", duration_s: float | None = None,
                      quiet: bool = False) -> Path:
    """Several runs side by side, at the same simulated time, with one strip for all.

    The runs share one set of exaggeration factors and the time axis; each panel is
    labelled, and the strip plots every run's PES in its label's colour. Options as in
    :func:`render_result`; ``labels`` default to the gains' descriptions.

    Returns
    -------
    Path
    """
    results = list(results)
    labels = [_default_label(r) for r in results] if labels is None else list(labels)
    return _render(results, labels, out_path, exaggerate=exaggerate,
                   head_exaggerate=head_exaggerate, slowmo=slowmo, width=width,
                   height=height, fps=fps, camera=camera, quiet=quiet, duration_s=duration_s)

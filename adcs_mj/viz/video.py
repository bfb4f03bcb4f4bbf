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
atomically through ``mediapy.VideoWriter``.

This module composes the frames and writes the files; its parts each have their own:
what a video shows and magnifies (:mod:`adcs_mj.viz.plan`), the 3-D scene
(:mod:`adcs_mj.viz.scene3d`), the strip chart and text (:mod:`adcs_mj.viz.overlay`), and
the encoder (:mod:`adcs_mj.viz.encoder`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from adcs_mj.errors import OptionError
from adcs_mj.simulation.results import SimulationResult, atomic_write
from adcs_mj.viz.encoder import default_permissions, encode_frames, read_video
from adcs_mj.viz.overlay import (
    _BG,
    _FG,
    _OUTLINE,
    _fit,
    _fmt_factor,
    _fonts,
    _Strip,
    draw_footer,
    draw_panel_labels,
)
from adcs_mj.viz.plan import (
    DEFAULT_FPS,
    DEFAULT_HEIGHT,
    DEFAULT_WIDTH,
    TARGET_DISPLACEMENT_M,
    TARGET_HEAD_OFFSET_M,
    TARGET_ROTATION_RAD,
    TARGET_VIDEO_S,
    Exaggeration,
    VideoPlan,
    _check_size,
    auto_exaggeration,
    auto_slowmo,
    frame_count,
    frame_times,
    nice_floor,
    video_plan,
    visual_pes,
    visual_qpos,
)
from adcs_mj.viz.scene3d import _Scene3D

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
        default_permissions(tmp)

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

"""Videos of a rack run: the cage and its drives in 3-D, without | with ADCS side by side.

Each panel replays one rack run (every drive's logged joints, mapped back into the
visual rack model of :func:`adcs_mj.physics.rack.build_rack_spec`) with its motion
exaggerated: the cage's pose on its mounts by one factor, every HDA's motion on its
mounts by another, and the victim's heads' offset from their track by a third (as the
single-drive video does, :func:`adcs_mj.viz.video.visual_pes`). The neighbours' arms
swing through their seeks at true scale. A white mark is the victim's track under its
heads, the sphere its heads (green within the write-fault threshold, red beyond); the
strip below plots the victim's PES of both runs. Rendering is MuJoCo's, headless
(:mod:`adcs_mj.viz.gl`); encoding is the H.264 of :class:`adcs_mj.viz.encoder.VideoEncoder`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from adcs_mj.errors import OptionError
from adcs_mj.simulation.results import atomic_write
from adcs_mj.viz.encoder import encode_frames
from adcs_mj.viz.overlay import (
    _BAND,
    _BG,
    _FG,
    _OUTLINE,
    _fit,
    _fmt_factor,
    _fonts,
    _Strip,
    draw_footer,
    draw_panel_labels,
    draw_strip_axes,
)
from adcs_mj.viz.plan import (
    _HEAD_RADIUS_M,
    DEFAULT_FPS,
    _check_size,
    _check_timing,
    _nice_ceil,
    auto_exaggeration,
    auto_slowmo,
    frame_times,
    nice_floor,
    visual_pes,
)
from adcs_mj.viz.scene3d import add_sphere, head_colour, pose_scene

__all__ = ["RackExaggeration", "rack_exaggeration", "RackVideo", "render_rack_comparison"]

#: The victim's peak PES is shown as this offset of its heads from their track, m
#: (larger than one drive's video: a rack is seen from further away).
RACK_TARGET_HEAD_OFFSET_M = 0.02

#: The cage's rest pose is shown with its motion magnified to at most this rotation
#: (rad) and this displacement (m): small beside the HDAs' own, so both read.
CAGE_TARGET_ROTATION_RAD = 0.03
CAGE_TARGET_DISPLACEMENT_M = 2e-3


@dataclass(frozen=True)
class RackExaggeration:
    """The factors a rack video magnifies by.

    Attributes
    ----------
    cage : float
        On the cage's displacement and rotation on its mounts.
    hda : float
        On every HDA's displacement and rotation relative to its frame.
    head : float
        On the victim's heads' offset from their track near the track.
    band_tracks : float
        PES beyond which the head's factor saturates, tracks.
    """

    cage: float
    hda: float
    head: float
    band_tracks: float


def _auto_factor(rot: float, disp: float, rot_target: float, disp_target: float) -> float:
    cands = [rot_target / rot if rot > 0 else math.inf,
             disp_target / disp if disp > 0 else math.inf]
    g = min(cands)
    return 1.0 if not math.isfinite(g) or g <= 1 else nice_floor(g)


def rack_exaggeration(runs: Sequence[Sequence], victim: int, *, exaggerate=None,
                      head_exaggerate=None, cage_exaggerate=None) -> RackExaggeration:
    """One set of factors for every panel of a rack video (so the panels compare).

    Parameters
    ----------
    runs : sequence of sequences of SimulationResult
        Per panel, the rack run's per-drive results.
    victim : int
        The drive whose heads are magnified.
    exaggerate, head_exaggerate, cage_exaggerate : float, optional
        The HDA's, the victim's heads' and the cage's factors (>= 1); default automatic:
        the HDAs' peak rotation to :data:`~adcs_mj.viz.video.TARGET_ROTATION_RAD` (their
        displacement to at most :data:`~adcs_mj.viz.video.TARGET_DISPLACEMENT_M`), the
        victim's peak PES to the single-drive video's head offset, the cage's peak to
        :data:`CAGE_TARGET_ROTATION_RAD` / :data:`CAGE_TARGET_DISPLACEMENT_M`, each
        rounded down to 1, 2 or 5 times a power of ten.
    """
    if cage_exaggerate is not None and not (isinstance(cage_exaggerate, (int, float))
                                            and math.isfinite(cage_exaggerate)
                                            and cage_exaggerate >= 1):
        raise OptionError("cage_exaggerate", cage_exaggerate, "a factor >= 1 (1 = true scale)")
    every = [r for run in runs for r in run]
    hda = auto_exaggeration(every, exaggerate=exaggerate, head_exaggerate=1.0).hda
    victims = [run[victim] for run in runs]
    ref = max(float(np.max(np.abs(r.signals["pes_tracks"]))) for r in victims)
    if head_exaggerate is None and ref > 0:
        per_track_m = _HEAD_RADIUS_M / victims[0].config.servo.tracks_per_rad
        a = RACK_TARGET_HEAD_OFFSET_M / (ref * per_track_m)
        head_exaggerate = 1.0 if a <= 1 else nice_floor(a)
    head = auto_exaggeration(victims, exaggerate=1.0,
                             head_exaggerate=1.0 if head_exaggerate is None else head_exaggerate)
    if cage_exaggerate is None:
        rot = max(float(np.max(np.abs(r.signals["frame_theta_rad"]))) for r in every)
        disp = max(float(np.max(np.hypot(r.signals["frame_x_m"], r.signals["frame_y_m"])))
                   for r in every)
        cage_exaggerate = _auto_factor(rot, disp, CAGE_TARGET_ROTATION_RAD,
                                       CAGE_TARGET_DISPLACEMENT_M)
    return RackExaggeration(float(cage_exaggerate), float(hda), head.head, head.band_tracks)


class _RackScene:
    """The visual rack, a free camera framing it, and the victim's marks."""

    def __init__(self, rack, cfgs, victim: int, width: int, height: int):
        import mujoco

        from adcs_mj.physics.model import physics_model
        from adcs_mj.physics.plant import DrivePlant
        from adcs_mj.physics.rack import build_rack_spec
        from adcs_mj.viz.gl import make_renderer, select_backend

        select_backend()
        self.mj = mujoco
        spec = build_rack_spec(rack, cfgs, visual=True)
        spec.worldbody.add_light(pos=[0.0, -0.4, 1.2], dir=[0.0, 0.3, -1.0],
                                 diffuse=[0.75, 0.75, 0.75], castshadow=False)
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        m = spec.compile()
        self.model, self.data = m, mujoco.MjData(m)
        self.victim = victim
        n = rack.drives
        # single-drive (mounted) qpos column -> rack qpos index, as RackStepper maps them
        ref = DrivePlant.from_model(physics_model(cfgs[0], "mounted", hammer=False)).model
        self.cols = []
        for i in range(n):
            pairs = []
            for j in range(ref.njnt):
                name = mujoco.mj_id2name(ref, mujoco.mjtObj.mjOBJ_JOINT, j)
                rname = {"frame_x": "cage_x", "frame_y": "cage_y",
                         "frame_theta": "cage_theta"}.get(name, f"d{i}_{name}")
                jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, rname)
                if jid >= 0:
                    kind = ("cage" if rname.startswith("cage") else
                            "arm" if name == "arm_hinge" else
                            "hda" if name.startswith("hda_") else "other")
                    pairs.append((int(ref.jnt_qposadr[j]), int(m.jnt_qposadr[jid]), kind))
            self.cols.append(pairs)
        self.renderer = make_renderer(m, height, width)
        mujoco.mj_forward(m, self.data)
        self.camera = self._camera(rack, width / height)
        # the victim's marks, in its HDA body's frame: its heads on track (arm at rest)
        self.hda_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"d{victim}_hda")
        self.head_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"d{victim}_head")
        d = self.data
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        self.track_local = mat.T @ (d.site_xpos[self.head_site] - pos)

    def _camera(self, rack, aspect: float):
        mj = self.mj
        xs = [p[0] for p in rack.positions_m]
        zs = [p[2] for p in rack.positions_m]
        cam = mj.MjvCamera()
        cam.type = mj.mjtCamera.mjCAMERA_FREE
        cam.elevation, cam.azimuth = -62.0, 90.0
        cam.lookat[:] = (0.5 * (min(xs) + max(xs)), 0.0, 0.5 * (min(zs) + max(zs)))
        half_w = 0.5 * (max(xs) - min(xs)) + 0.11
        half_h = 0.12 + 0.5 * (max(zs) - min(zs))
        tan = math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        cam.distance = 1.02 * max(half_h / tan, half_w / (tan * aspect)) + 0.05
        return cam

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None

    def render(self, qpos: np.ndarray, on_track: bool, out: np.ndarray) -> np.ndarray:
        mj, m, d = self.mj, self.model, self.data
        r = self.renderer
        pose_scene(mj, m, d, r, self.camera, qpos)
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        track = mat @ self.track_local + pos
        head = d.site_xpos[self.head_site].copy()
        lift = np.array([0.0, 0.0, 0.012])
        add_sphere(mj, r.scene, track + lift, 0.007, (1.0, 1.0, 1.0, 0.6))
        add_sphere(mj, r.scene, head + 1.5 * lift, 0.006, head_colour(on_track))
        r.render(out=out)
        return out


class _VictimStrip(_Strip):
    """The strip chart of the victim's PES: its scale fits the largest run's peak, the
    band is the write-fault threshold (drawn when it is inside the scale)."""

    def __init__(self, width, height, results, span_s, font, bold, write_fault):
        from PIL import Image, ImageDraw

        self.w, self.h = width, height
        self.font, self.bold = font, bold
        # the margins shrink with a narrow frame: at the smallest accepted width (64 px)
        # the fixed 56 + 10 left the plot box a negative width
        self.left, self.right = min(56, width // 4), min(10, width // 16)
        self.top, self.bottom = 20, 20
        self.x0, self.x1 = self.left, width - self.right
        self.y0, self.y1 = self.top, height - self.bottom
        self.span_ms = span_s * 1e3
        ref = max(float(np.max(np.abs(r.signals["pes_tracks"]))) for r in results)
        self.ylim = _nice_ceil(1.15 * ref) if ref > 0 else 1.0
        self.traces = []
        for r in results:
            t_ms = r.signals["time_s"] * 1e3
            keep = t_ms <= self.span_ms + 1e-9
            py = self._y(np.clip(r.signals["pes_tracks"][keep], -self.ylim, self.ylim))
            self.traces.append((t_ms[keep], np.column_stack([self._x(t_ms[keep]), py])))
        img = Image.new("RGB", (width, height), _BG)
        d = ImageDraw.Draw(img)
        if write_fault < self.ylim:
            ytop, ybot = self._y(np.array([write_fault, -write_fault]))
            d.rectangle([self.x0, ytop, self.x1, ybot], fill=_BAND)
        draw_strip_axes(d, self, font)
        band = (f"; green band: write fault \u00b1{write_fault:g}" if write_fault < self.ylim
                else "")
        title = _fit(font, self.x1 - self.x0, [
            f"victim's track position error (PES) in tracks vs time in ms{band}",
            "victim's PES, tracks, vs ms"])
        d.text((self.x0, 3), title, font=font, fill=_FG)
        self.background = img


class RackVideo:
    """The frames of a rack video: panels side by side over the victim's PES strip.

    Parameters
    ----------
    runs : sequence of sequences of SimulationResult
        Per panel, one rack run (:func:`adcs_mj.simulation.rack.run_rack`, signals
        ``"all"``), every panel the same rack.
    rack : RackConfig
    labels : sequence of str
        One per panel.
    victim : int
        The drive whose heads and PES are shown.
    write_fault_tracks : float
        Heads within it are drawn green, beyond it red, tracks.
    exaggerate, head_exaggerate, cage_exaggerate, slowmo, fps, width, height
        As in :func:`render_rack_comparison`.
    """

    def __init__(self, runs, rack, labels, victim: int, *, write_fault_tracks: float = 0.15,
                 exaggerate=None, head_exaggerate=None, cage_exaggerate=None,
                 slowmo=None, fps=DEFAULT_FPS, width: int = 640, height: int = 360):
        runs = [list(r) for r in runs]
        if not runs or len(labels) != len(runs):
            raise OptionError("labels", list(labels), f"{len(runs)} labels, one per run")
        if any(len(r) != rack.drives for r in runs):
            raise OptionError("runs", [len(r) for r in runs],
                              f"{rack.drives} results per run, one per drive")
        if not 0 <= victim < rack.drives:
            raise OptionError("victim", victim, f"a drive from 0 to {rack.drives - 1}")
        _check_size(width, height)
        _check_timing(fps, slowmo)
        self.runs, self.labels, self.rack, self.victim = runs, list(labels), rack, victim
        self.width, self.height, self.fps = width, height, float(fps)
        self.write_fault = float(write_fault_tracks)
        self.span_s = min(float(r[0].signals["time_s"][-1]) for r in runs)
        if not self.span_s > 0:
            raise OptionError("runs", self.span_s, "runs of at least two servo samples")
        self.slowmo = auto_slowmo(self.span_s) if slowmo is None else float(slowmo)
        self.ex = rack_exaggeration(runs, victim, exaggerate=exaggerate,
                                    head_exaggerate=head_exaggerate,
                                    cage_exaggerate=cage_exaggerate)
        self.t_frames = frame_times(self.span_s, self.slowmo, self.fps)
        font_px = max(10, round(height / 36))
        self.font, self.bold = _fonts(font_px)
        self.big_bold = _fonts(round(font_px * 1.2))[1]
        self.info_h = font_px + 10
        strip_h = max(80, round(height * 0.28))
        self.view_h = height - self.info_h - strip_h
        n = len(runs)
        self.xs = [round(i * width / n) for i in range(n + 1)]
        self.scenes: dict[int, _RackScene] = {}
        try:
            for i in range(n):
                w = self.xs[i + 1] - self.xs[i]
                if w not in self.scenes:
                    self.scenes[w] = _RackScene(rack, [r.config for r in runs[i]], victim, w,
                                                self.view_h)
        except BaseException:
            self.close()
            raise
        self.bufs = {w: np.empty((self.view_h, w, 3), np.uint8) for w in self.scenes}
        self.strip = _VictimStrip(width, strip_h, [r[victim] for r in runs], self.span_s,
                                  self.font, self.bold, self.write_fault)
        ex = self.ex
        c, g, a, k = (f"\u00d7{_fmt_factor(v)}" for v in (ex.cage, ex.hda, ex.head,
                                                           self.slowmo))
        self.factors = (f"cage motion {c}, HDA motion {g}, victim's head offset {a}, "
                        f"slow motion {k}")
        room = width - 28 - self.bold.getlength("t = 000.00 ms")
        self.factors_short = _fit(self.font, room, [
            f"cage {c}   HDA {g}   victim's heads {a}   slow motion {k}",
            f"cage {c} \u00b7 HDA {g} \u00b7 heads {a} \u00b7 slow {k}"])

    def close(self) -> None:
        for sc in self.scenes.values():
            sc.close()
        self.scenes = {}

    def qpos(self, run, t_s: float, scene: _RackScene) -> np.ndarray:
        """The rack's exaggerated qpos of one run at simulated time ``t_s``."""
        q = np.zeros(scene.model.nq)
        ex = self.ex
        for i, r in enumerate(run):
            sig = r.signals
            t = sig["time_s"]
            k = min(int(np.searchsorted(t, t_s, side="right")) - 1, len(t) - 1)
            k = max(k, 0)
            for col, adr, kind in scene.cols[i]:
                v = float(np.interp(t_s, t, sig["qpos"][:, col]))
                if kind == "cage":
                    if i:  # the cage's pose: every drive logs it; drive 0's is used
                        continue
                    v *= ex.cage
                elif kind == "hda":
                    v *= ex.hda
                elif kind == "arm" and i == self.victim:
                    target = float(sig["target_tracks"][k]) if "target_tracks" in sig else 0.0
                    pes = float(np.interp(t_s, t, sig["pes_tracks"]))
                    v = (target + float(visual_pes(np.array([pes]), ex.head,
                                                   ex.band_tracks)[0])) \
                        / r.config.servo.tracks_per_rad
                q[adr] = v
        return q

    def frame(self, t_s: float) -> np.ndarray:
        """The video frame at simulated time ``t_s``, (height, width, 3) uint8."""
        from PIL import Image, ImageDraw

        img = Image.new("RGB", (self.width, self.height), _BG)
        pes = []
        for i, run in enumerate(self.runs):
            w = self.xs[i + 1] - self.xs[i]
            sc = self.scenes[w]
            v = run[self.victim].signals
            p = float(np.interp(t_s, v["time_s"], v["pes_tracks"]))
            pes.append(p)
            view = sc.render(self.qpos(run, t_s, sc), abs(p) <= self.write_fault,
                             self.bufs[w])
            img.paste(Image.fromarray(view), (self.xs[i], 0))
        img.paste(self.strip.draw(t_s), (0, self.view_h + self.info_h))
        d = ImageDraw.Draw(img)
        draw_panel_labels(d, self.xs, self.labels, self.view_h, self.big_bold)
        for i in range(len(self.runs)):
            d.text((self.xs[i] + 6, 8 + self.big_bold.size),
                   f"victim (drive {self.victim}) PES {pes[i]:+.4f} tracks", font=self.font,
                   fill=_FG, **_OUTLINE)
        draw_footer(d, t_s, self.width, self.view_h + self.info_h // 2, self.bold, self.font,
                    self.factors_short)
        return np.asarray(img)

    def record(self) -> dict:
        """What the video shows (for the sidecar and the CLI)."""
        ex = self.ex
        return {"frames": len(self.t_frames), "fps": self.fps, "slowmo": self.slowmo,
                "span_ms": self.span_s * 1e3, "video_s": len(self.t_frames) / self.fps,
                "cage_exaggerate": ex.cage, "exaggerate": ex.hda, "head_exaggerate": ex.head,
                "head_band_tracks": ex.band_tracks, "width": self.width,
                "height": self.height, "labels": list(self.labels), "victim": self.victim,
                "factors": self.factors}

    def write(self, out_path, quiet: bool = True, sidecar: dict | None = None) -> Path:
        """Encode every frame to ``out_path`` (H.264 MP4, atomically) and its ``.json``
        sidecar (:meth:`record`, plus ``sidecar``: the runs' records)."""
        from adcs_mj.jsonio import strict_json

        out_path = Path(out_path)
        if out_path.suffix.lower() != ".mp4":
            raise OptionError("out_path", str(out_path), "a file name ending in .mp4")
        encode_frames(out_path, self.frame, self.t_frames, self.width, self.height, self.fps,
                      self.factors, quiet)
        rec = {"video": out_path.name, **self.record(), **(sidecar or {})}

        def write_json(tmp):
            with open(tmp, "w") as fh:
                fh.write(strict_json(rec, indent=1) + "\n")

        atomic_write(out_path.with_suffix(".json"), write_json)
        return out_path


def render_rack_comparison(runs, rack, out_path, *, labels=("without ADCS (L = 0)",
                                                            "with ADCS (L = L_opt)"),
                           victim: int = 0, write_fault_tracks: float = 0.15,
                           exaggerate=None, head_exaggerate=None, cage_exaggerate=None,
                           slowmo=None, fps=DEFAULT_FPS, width: int = 640, height: int = 360,
                           quiet: bool = True, sidecar: dict | None = None):
    """Render rack runs side by side as an H.264 MP4 (see :class:`RackVideo`).

    Parameters
    ----------
    runs : sequence of sequences of SimulationResult
        Per panel one rack run, all of the same rack.
    rack : RackConfig
    out_path : str or Path
        ``.mp4``; written atomically with a ``.json`` sidecar beside it.
    labels : sequence of str
        One per panel.
    victim : int
    write_fault_tracks : float
        Green/red threshold of the victim's heads, tracks.
    exaggerate, head_exaggerate, cage_exaggerate : float, optional
        HDA, victim's heads and cage factors (default :func:`rack_exaggeration`).
    slowmo : float, optional
        Video seconds per simulated second (default: the run plays in 2.4-6 s).
    fps : float
    width, height : int
        Even pixels.
    quiet : bool
        No progress on stderr.
    sidecar : dict, optional
        Extra entries of the sidecar (the runs' records).

    Returns
    -------
    (Path, dict)
        The video and :meth:`RackVideo.record`.
    """
    video = RackVideo(runs, rack, labels, victim, write_fault_tracks=write_fault_tracks,
                      exaggerate=exaggerate, head_exaggerate=head_exaggerate,
                      cage_exaggerate=cage_exaggerate, slowmo=slowmo, fps=fps, width=width,
                      height=height)
    try:
        path = video.write(out_path, quiet=quiet, sidecar=sidecar)
        return path, video.record()
    finally:
        video.close()

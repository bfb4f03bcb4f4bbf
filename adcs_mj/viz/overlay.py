"""The 2-D parts of a video frame: colours, fonts, the PES strip chart, labels and footer.

Drawn with Pillow over MuJoCo's 3-D views (:mod:`adcs_mj.viz.scene3d`); shared by the
single-drive videos (:mod:`adcs_mj.viz.video`) and the rack's (:mod:`adcs_mj.viz.rack_video`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from adcs_mj.viz.plan import _nice_ceil, _pes_reference

__all__ = ["draw_strip_axes", "draw_panel_labels", "draw_footer"]

# Colours (RGB) of the runs in the strip and their panel labels, in order.
_RUN_COLOURS = ((255, 120, 70), (70, 200, 255), (190, 140, 255), (140, 230, 120))
_BG = (22, 24, 28)
_FG = (225, 228, 232)
_GRID = (60, 64, 72)
_BAND = (40, 90, 55)
#: Text drawn over the 3D views: outlined so that it reads on any background.
_OUTLINE = {"stroke_width": 2, "stroke_fill": (0, 0, 0)}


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

        # a supervised run's feed state (docs/faults.md): where it was not trusted
        self.feed = [_feed_spans(r, self.span_ms) for r in results]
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
        # one bar per run along the bottom (a subclass's strip may have none)
        for i, spans in enumerate(getattr(self, "feed", ())):
            y = self.y1 - 4 - 5 * i
            for t0, t1, colour in spans:
                if t0 < t_ms:
                    d.rectangle([float(self._x(t0)), y - 3, float(self._x(min(t1, t_ms))), y],
                                fill=colour)
        x = float(self._x(np.array([t_ms]))[0])
        d.line([(x, self.y0), (x, self.y1)], fill=(240, 240, 240), width=1)
        return img


#: The feed's state in the PES strip: fading out or in (amber), off (red).
_FEED_COLOURS = {1: (240, 180, 60), 2: (230, 70, 60), 3: (240, 180, 60)}


def _feed_spans(result, span_ms: float) -> list:
    """``(t0_ms, t1_ms, colour)`` where a supervised run's ADCS feed was not trusted, and
    a white tick at each fault's start; empty for an unsupervised run without faults."""
    sig = result.signals
    out = []
    for f in result.config.sensor.faults:
        t = 1e3 * f.start_s
        if t <= span_ms:
            out.append((t, t + 0.004 * span_ms, (245, 245, 245)))
    state = sig.get("ctl_supervisor_state")
    if state is None:
        return out
    t_ms = 1e3 * sig["time_s"]
    dt = t_ms[1] - t_ms[0] if len(t_ms) > 1 else 0.0
    edges = np.flatnonzero(np.diff(np.r_[-1.0, state, -1.0]))
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        colour = _FEED_COLOURS.get(int(state[a]))
        if colour is not None and t_ms[a] <= span_ms:
            out.append((t_ms[a], t_ms[b - 1] + dt, colour))
    return out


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

"""Drawing: computed arrays and simulation results turned into files; nothing is simulated.

- :mod:`adcs_mj.viz.plots` -- matplotlib figures of the analyses and of runs (Agg, headless);
- :mod:`adcs_mj.viz.video` -- 3-D videos and stills of recorded runs (H.264 MP4, PNG);
- :mod:`adcs_mj.viz.gl` -- the headless OpenGL back-end (EGL or OSMesa) for the videos;
- :mod:`adcs_mj.viz.report` -- the reproduction report as Markdown and HTML.

What to simulate for a figure or a video is decided in :mod:`adcs_mj.studies`.
Submodules are imported on use.
"""

__all__ = ["gl", "plots", "report", "video"]

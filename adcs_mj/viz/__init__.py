"""Drawing: computed arrays and simulation results turned into files; nothing is simulated.

- :mod:`adcs_mj.viz.plots` -- matplotlib figures of the analyses and of runs (Agg, headless),
  by concept: frequency responses, time series, studies' summaries, one shared style;
- :mod:`adcs_mj.viz.video` -- 3-D videos and stills of recorded runs (H.264 MP4, PNG),
  composed from :mod:`~adcs_mj.viz.plan` (what a video shows and magnifies),
  :mod:`~adcs_mj.viz.scene3d` (the drive in 3-D), :mod:`~adcs_mj.viz.overlay` (strip
  chart, labels) and :mod:`~adcs_mj.viz.encoder` (mediapy's writer, clean interrupts);
- :mod:`adcs_mj.viz.rack_video` -- the rack's video, from the same parts;
- :mod:`adcs_mj.viz.gl` -- the headless OpenGL back-end (EGL or OSMesa) for the videos;
- :mod:`adcs_mj.viz.report` -- the reproduction report as Markdown and HTML.

What to simulate for a figure or a video is decided in :mod:`adcs_mj.studies`.
Submodules are imported on use.
"""

__all__ = ["gl", "plots", "report", "video"]

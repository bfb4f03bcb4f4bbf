"""Studies: the code that runs simulations and analyses for presentation.

A study decides what to simulate or compute, runs it, and hands arrays and results to
:mod:`adcs_mj.viz` to be drawn (figures, videos, Markdown/HTML); the ``adcs-mj``
commands only parse their options, call a study and print what it returns.

Modules, by concept:

- :mod:`adcs_mj.studies.pairs` -- the same run without ADCS (L = 0) and with it
  (:func:`~adcs_mj.studies.pairs.run_pair`), the comparison every study makes;
- :mod:`adcs_mj.studies.analysis` -- the analytic model's numbers (``adcs-mj analyze``);
- :mod:`adcs_mj.studies.seek_stats` -- mean seek time over a seeded mix of seek
  lengths (``adcs-mj seek-stats``);
- :mod:`adcs_mj.studies.videos` -- simulate, then render a video (``adcs-mj render``,
  the demo's wind-up video);
- :mod:`adcs_mj.studies.demo` -- the demo's numbers, plots and video (``adcs-mj demo``);
- :mod:`adcs_mj.studies.references` -- analytic counterparts of MuJoCo runs (wind-up,
  hammer tap) that the report compares against;
- :mod:`adcs_mj.studies.report` -- the reproduction report (``adcs-mj reproduce``): a
  registry of sections, one module each with its prose in a Markdown template.

Submodules are imported on use (most import MuJoCo).
"""

__all__ = ["analysis", "demo", "pairs", "references", "report", "seek_stats", "videos"]

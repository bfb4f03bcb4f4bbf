"""Public benchmarks of head-positioning servos, scored as their authors score them.

- :mod:`adcs_mj.benchmarks.ieej_2022` -- the IEEJ 2022 HDD benchmark (a dual-stage
  3.5-inch drive under rotational vibration, fan vibration and run-out).
"""

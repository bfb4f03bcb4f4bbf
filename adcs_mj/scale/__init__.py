"""Fast and at scale: the batched engine, sweeps and Monte Carlo studies, executors, bench.

Modules, by concept (see ``docs/sweeps.md``):

- :mod:`adcs_mj.scale.batch` -- N drives on a ``mujoco.batch.Batch``, the servo and
  ADCS vectorised in numpy, world by world bit-identical to the Simulator;
- :mod:`adcs_mj.scale.spec` -- what a sweep varies: factors, grids, distributions, the
  seeded plan of rows;
- :mod:`adcs_mj.scale.sweep` -- chunked, resumable sweeps, their table and record, the
  built-in tolerance study;
- :mod:`adcs_mj.scale.executors` -- local processes, one process, Dask;
- :mod:`adcs_mj.scale.plots` -- the sweep's plots;
- :mod:`adcs_mj.scale.bench` -- the step-cost benchmark of ``adcs-mj bench``.

Submodules are imported on use (the batched engine imports MuJoCo).
"""

__all__ = ["batch", "bench", "executors", "plots", "spec", "sweep"]

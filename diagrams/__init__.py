"""basesense.diagrams: the experiments, in layers that import only downward.

- ``analysis``: the engine (linearize, stability limits, divergence, signals, plots, the scenario
  registry, sweeps); it never imports a scenario;
- ``scenarios``: one module per scenario, each declaring its ``SPEC`` for the engine;
- ``studies``: multi-run work (calibration run, misalignment envelope, stability table, compliance
  identification, limits confirmed by simulation);
- ``cli`` (``basesense``, also ``python -m basesense.diagrams``) and ``report`` (``make demo``).
"""

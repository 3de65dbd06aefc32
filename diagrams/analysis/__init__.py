"""The analysis engine: ``linearize`` (sampled and continuous linearizations with named, unit-tagged
channels), ``stability`` (limits by bisection, ``ConfirmedLimit``), ``divergence``, ``signals``,
``plots``, ``configs`` (typed YAML: load, dump, ``--set key=value``), ``registry`` (scenario names ->
``module:SPEC``), ``sweep`` and ``runtime``. Nothing here imports a scenario."""

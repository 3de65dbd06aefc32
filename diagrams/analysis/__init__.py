"""The analysis engine: ``linearize`` (sampled and continuous linearizations with named, unit-tagged
channels), ``stability`` (limits by bisection, ``ConfirmedLimit``), ``divergence``, ``signals``,
``plots``, ``registry`` (scenario names -> ``module:SPEC``; typed configs as YAML), ``sweep``,
``config_overrides`` (``--set key=value``) and ``runtime``. Nothing here imports a scenario."""

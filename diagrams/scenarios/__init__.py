"""One module per scenario, each with its config dataclass, its diagram, its run and its ``SPEC`` for the
engine: ``static`` (and the ``hold`` loop), ``single_joint``, ``calibration_pose``, ``estimation``,
``tracking`` (with ``tracking_plots``), ``insertion``, ``tool_change``, ``press_loop``,
``admittance_contact_loop``, ``stiff_contact``. ``basesense scenarios`` lists them."""

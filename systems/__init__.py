"""basesense.systems: what a controller cabinet computes, as Drake systems and their builders.

- sensor electronics: ``load_cell_bridges``, ``strain_gauge_plate``, ``bridge_electronics``,
  ``six_axis_sensor_noise``, ``charge_amplifiers``, ``quantized_encoder``, ``encoder_differentiator``;
- the base-sensor plug-ins: ``base_sensors`` (the registry: a mount type to its sensor chain),
  ``base_sensor_chain`` (what a chain is), ``wrench_sources`` (the sources' typed configs);
- estimators: ``base_wrench_reconstruction``, ``base_wrench_compensator``, ``tare``,
  ``ee_wrench_solver``, ``base_sensor_joint_torques`` (BSC), ``chain_sensor_estimator``, over the
  estimator's own ``arm_model``; ``base_sensor_wrench_estimate`` wires the whole chain
  (``AddBaseSensorWrenchEstimate``);
- controllers: ``joint_pd_controller``, ``bsc_torque_loop``, ``admittance_law``, ``differential_ik``,
  ``position_based_force_control``, ``tcp_path`` (the trajectory generator), ``parameter_switch``;
  ``admittance_inner_loop`` wires admittance, IK and joint loop (``AddAdmittanceInnerLoop``);
- offline identification: ``calibration`` (the base sensors, Gattringer et al. 2021 §4),
  ``compliance_identification`` (Lange et al. eqs. 18-22), ``observability``.
"""

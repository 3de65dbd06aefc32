# The Titan II on its six-axis base sensor, BSC 2000 Table 3's task (the 0.5 deg triangle on joint 3, two periods)
# under BSC-based P at the paper's rule's gains as recorded (RECORDED_RULE_GAINS in
# diagrams/scenarios/titan2_tracking.py): the one tracking scenario, its hydraulic family. A gain sweep:
#   basesense run tracking --config titan2_small_triangle --out out/titan2
#   basesense sweep tracking --config titan2_small_triangle --grid family.bsc_ki=5,14.086,30 --out out/sweep
station:
  arm: titan2
  q0: [0.0, -0.5235987755982988, 1.0471975511965976, -0.5235987755982988, 0.0, 0.0]
task: small_triangle
family: !HydraulicFamily
  kp: 3617.52
  ki: 37507.8
  bsc_ki: 14.086

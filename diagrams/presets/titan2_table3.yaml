# BSC 2000 Table 3 on the Titan II: the 0.5 deg triangle on joint 3, two periods, PI against BSC-based P, at the
# paper's rule's gains as `basesense track --arm titan2 --task small_triangle` found them (RECORDED_RULE_GAINS in
# diagrams/scenarios/titan2_tracking.py); remove the three gains to search them again (minutes).
#   basesense run titan2_tables --config titan2_table3 --out out/table3
tasks: [small_triangle]
controllers: [pi, bsc, p]
scenario:
  kp: 3617.52
  ki: 37507.8
  bsc_ki: 14.086

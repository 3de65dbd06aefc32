# BSC 2000 Table 2 on the Titan II: the 1.5 deg triangle on joint 3, two periods, PI against BSC-based P, at the
# rule's recorded gains (see titan2_table3.yaml).
#   basesense run titan2_tables --config titan2_table2 --out out/table2
tasks: [triangle]
controllers: [pi, bsc, p]
scenario:
  kp: 3617.52
  ki: 51849.7
  bsc_ki: 17.0145

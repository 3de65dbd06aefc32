# BSC 2000 Table 2 on the Titan II: the 1.5 deg triangle on joint 3, two periods, PI against BSC-based P, at the
# rule's recorded gains (see titan2_table3.yaml).
#   basesense run titan2_tables --config titan2_table2 --out out/table2
tasks: [triangle]
controllers: [pi, bsc]
scenario:
  kp: 30642.6
  ki: 674373.0
  bsc_ki: 2660.3

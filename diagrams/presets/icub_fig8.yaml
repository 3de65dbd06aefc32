# The iCub arm paper's Figs. 7c-10 with every error source on (the study's defaults, written out where the
# paper sets them): the pushed arm of Fig. 8, the elbow swing of Fig. 9, the EE wrench of Fig. 10.
#   basesense run icub_study --config icub_fig8 --out out/icub
push_duration: 20.0
payload: 1.0
elbow_speeds_deg_s: [90.0, 180.0]
seed: 0

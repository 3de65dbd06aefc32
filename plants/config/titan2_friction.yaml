# Schilling Titan II joint friction, joint side [N m, N m s/rad, rad/s]. All [EST]: no public
# identification. The BSC paper calls it "very high" and its slow, small motions "dominated by
# difficult-to-model nonlinear joint and actuator friction" (§4); Lischinsky, Canudas de Wit and
# Morel (1999) report friction up to about 30 % of the nominal torque on this arm. Hydraulic seal
# friction in servo-valve arms is commonly 2-10 % of the maximum torque as Coulomb friction.
#
# Here: breakaway 8 % of each joint's effort limit (96 N m on joints 1-2, 49 N m on joint 3),
# Coulomb 6 %, the same both ways; viscous 5 % of the effort limit per rad/s (seals and the
# valve's flow-pressure damping is in the actuator model); Stribeck velocity 0.005 rad/s.
breakaway_pos: [96.0, 96.0, 48.8, 14.4, 8.8, 8.0]
breakaway_neg: [96.0, 96.0, 48.8, 14.4, 8.8, 8.0]
coulomb_pos:   [72.0, 72.0, 36.6, 10.8, 6.6, 6.0]
coulomb_neg:   [72.0, 72.0, 36.6, 10.8, 6.6, 6.0]
viscous:       [60.0, 60.0, 30.5, 9.0, 5.5, 5.0]
stribeck_velocity: [0.005, 0.005, 0.005, 0.005, 0.005, 0.005]
presliding_displacement: 2.0e-5
stick_damping_time: 4.0e-3
stick_model: anchor

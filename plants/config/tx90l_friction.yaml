# Staubli TX90L joint friction, joint side [N m, N m s/rad, rad/s]. [EST]: Staubli
# publishes no friction data. Breakaway about 3 % of each joint's manual effort limit
# (318, 130, 65, 34, 29, 11 N m; typical for harmonic/cycloidal drives of this class),
# Coulomb 85 % of breakaway, asymmetry +/- 5 %; viscous from the arm spec.
breakaway_pos: [9.5, 3.9, 2.0, 1.0, 0.87, 0.33]
breakaway_neg: [10.5, 4.3, 2.2, 1.1, 0.96, 0.36]
coulomb_pos:   [8.1, 3.3, 1.7, 0.85, 0.74, 0.28]
coulomb_neg:   [8.9, 3.7, 1.9, 0.94, 0.82, 0.31]
viscous:       [8.0, 8.0, 5.0, 1.0, 1.0, 0.3]
stribeck_velocity: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
presliding_displacement: 2.0e-5
stick_damping_time: 4.0e-3
stick_model: anchor

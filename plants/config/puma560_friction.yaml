# PUMA 560 joint friction, joint side [N m, N m s/rad, rad/s].
#
# Joint 1 breakaway: 5-6 N m, as measured on the BSC papers' PUMA ("the dry friction is
# more than 5 N m", Morel & Dubowsky 1996 Fig. 5; the 2000 journal paper). We do not use
# the consensus set's |G| Tc = 24.7 / 27.2 N m: that value is Armstrong's for another
# PUMA 560 (reflected motor Coulomb friction of a 1980s arm); the papers we reproduce
# measured their own robot, and BSC results depend on friction being a few N m, not 25.
# The consensus asymmetry of joint 1 (0.395 vs 0.435 motor side) is kept: 5.24 / 5.76.
#
# Joints 2-6: Coulomb levels |G| Tc+/- from the consensus set (reference table 1.1,
# joint-side equivalents); breakaway 15 % above Coulomb [EST]; joint 1 Coulomb likewise
# 15 % below its breakaway. Viscous: B G^2 from the consensus set. Stribeck velocity
# 0.01 rad/s [EST].
breakaway_pos: [5.24, 15.62, 8.15, 0.98, 0.77, 0.35]
breakaway_neg: [5.76, 8.80, 6.49, 1.48, 1.20, 0.93]
coulomb_pos:   [4.55, 13.58, 7.09, 0.852, 0.666, 0.304]
coulomb_neg:   [5.01, 7.65, 5.64, 1.285, 1.043, 0.805]
viscous:       [5.80, 9.50, 3.98, 0.412, 0.427, 0.216]
stribeck_velocity: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
presliding_displacement: 2.0e-5
stick_damping_time: 4.0e-3
stick_model: anchor

# iCub right arm joint friction, joint side [N m, N m s/rad, rad/s]. All [EST]: the iCub models
# carry no friction (robotology/icub-models#32 calls their Gazebo defaults arbitrary), and the
# iCub arm paper does not report it.
#
# The joint torque sensors of the paper sit on the link side of the friction (the elbow's and the
# shoulder roll's on the joint structure after the transmission), and the F/T sensor sees the
# links, so friction enters neither the sensors nor the estimates the paper compares; it only
# shapes how the position loop tracks. Levels: a few per cent of the joints' effort limits, as
# for harmonic drives of this size (breakaway 0.3 N m on the shoulder and elbow, 0.05 N m on
# the wrist), Coulomb 20 % below breakaway.
breakaway_pos: [0.3, 0.3, 0.3, 0.3, 0.05, 0.05]
breakaway_neg: [0.3, 0.3, 0.3, 0.3, 0.05, 0.05]
coulomb_pos:   [0.24, 0.24, 0.24, 0.24, 0.04, 0.04]
coulomb_neg:   [0.24, 0.24, 0.24, 0.24, 0.04, 0.04]
viscous:       [0.05, 0.05, 0.05, 0.05, 0.01, 0.01]
stribeck_velocity: [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
presliding_displacement: 2.0e-5
stick_damping_time: 4.0e-3
stick_model: anchor

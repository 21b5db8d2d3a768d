# Does Coulomb friction in the joints change the operated arm's 3 Hz and 7 Hz vibration in
# the paper's spectra?  `flexarm sweep` of experiment 1 (IK + P, Kp = 3, 100 Hz, motor-shaft
# encoders, the paper's rate-step start) with the same Coulomb torque F_c on all three
# joints (`joints[*]`), from none to a tenth of joint 1-2's 30 N m torque limit; the
# regularised law's smoothing velocity stays at its default 1 mrad/s. An extension study:
# the gifu-3dof preset has no Coulomb friction. docs/experiments.md ("Joint Coulomb
# friction and the paper's 3 and 7 Hz peaks") gives the result; a peak needs 5x the noise
# floor of its band.
#
#   flexarm sweep examples/gifu-3dof_friction_sweep.yaml --out friction-sweep --json
robot: gifu-3dof
run: experiment ik
parameters:
  joints[*].motor.coulomb: {values: [0.0, 0.1, 0.3, 1.0, 3.0]}
samples: {kind: grid}
metrics: [tip_peak_3hz_m, tip_peak_7hz_m, tip_noise_floor_m, true_tip_peak_3hz_axes_m,
          true_tip_peak_7hz_axes_m, strain_peak_3hz_v, strain_peak_7hz_v, strain_noise_floor_v,
          rms_error_m, peak_joint_velocity_rad_s]

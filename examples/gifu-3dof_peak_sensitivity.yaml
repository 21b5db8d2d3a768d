# Can any plausible servo gain or structural damping make the operated arm's 3 Hz and 7 Hz
# vibration visible in the paper's spectra?  `flexarm sweep` of experiment 1 (IK + P,
# Kp = 3, 100 Hz, motor-shaft encoders, the paper's rate-step start) over the parameters
# the paper does not state: the velocity-loop gains of the three servo amplifiers from
# half to twice the first guess, and the modal damping of both links from 0.3 % to 2 %
# (bars of steel and aluminium). docs/experiments.md ("Why the 3 and 7 Hz peaks stay
# unreproduced") gives the result; a peak needs 5x the noise floor of its band.
#
#   flexarm sweep examples/gifu-3dof_peak_sensitivity.yaml --out peak-sensitivity
robot: gifu-3dof
run: experiment ik
parameters:
  joints[0].motor.velocity_gain: {range: [30.0, 120.0]}
  joints[1].motor.velocity_gain: {range: [30.0, 120.0]}
  joints[2].motor.velocity_gain: {range: [15.0, 60.0]}
  joints[1].link.damping: {range: [0.003, 0.02]}
  joints[2].link.damping: {range: [0.003, 0.02]}
samples: {kind: latin-hypercube, n: 40, seed: 1}
metrics: [tip_peak_3hz_m, tip_peak_7hz_m, tip_noise_floor_m, true_tip_peak_3hz_axes_m,
          true_tip_peak_7hz_axes_m, strain_peak_3hz_v, strain_peak_7hz_v, strain_noise_floor_v]

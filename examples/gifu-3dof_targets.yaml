# What the paper (Maeno et al.) reports about its arm as operated, the targets of the
# one calibration of the gifu-3dof preset (docs/robot-description.md, "gifu-3dof
# calibration"). The arm runs the circle (centre (0, 0.8, 0.5) m) with its speed-control
# servo amplifiers and the joint P loop, Kp = 3, sampled at 100 Hz (section 2).
# - Figs. 4b, 7, 8b and the conclusion: "resonant frequency ... approximately 3 Hz with a
#   second peak at around 7 Hz". The two lowest modes that ring (a spectral peak needs
#   Q = 1/(2 zeta) >= 2.5, zeta < 0.2: max_damping) are paired with them by order.
#   Tolerances from the printed digits: 3 +- 0.5 Hz, 7 +- 0.5 Hz.
# - Fig. 4a: the self-weight sag makes the circle's radius and centre err by "less than
#   1 cm"; the paper prints no sag. 6 mm +- 50 % (3-9 mm), the middle of what a < 1 cm
#   error from bending allows (the preset's design value).
- name: circle
  tip: [0.0, 0.8, 0.5]
  loop: operated
  kp: 3.0
  sample_period: 0.01
  max_damping: 0.2
  frequencies_hz:
    - {value: 3.0, tolerance: 0.17}
    - {value: 7.0, tolerance: 0.07}
  static_tip_deflection_m: {value: 0.006, tolerance: 0.5}

# The DMA - Sapienza single flexible link of the lecture seed (002, "Rest-to-rest motion:
# experimental results on DMA Sapienza flexible link"): l = 0.655 m, rho = 0.7733 kg/m,
# EI = 6.22 N m^2, a direct-drive hub whose inertia J0 the lecture does not give.
# The link turns in the horizontal plane (no gravity) on its hub: a pinned link with hub
# inertia J0 = joints[0].hub.inertia[2] (about the joint axis z). The hub inertia below is
# a first guess; `flexarm calibrate` fits it to the measured 14.4 / 34.2 / 69.3 Hz
# (examples/dma_link_targets.yaml, docs/calibration.md).
name: dma-link
description: DMA Sapienza one-link flexible arm (lecture seed), pinned hub with inertia J0
planar: {gravity: false}
actuator: torque
joints:
  - name: hub
    dh: {alpha: 0.0, d: 0.0}
    hub: {mass: 0.0, inertia: [0.0, 0.0, 0.001]}
    motor: {rotor_inertia: 0.0, gear_ratio: 1}
    link:
      length: 0.655
      section: {shape: raw, rhoA: 0.7733, EI_in: 6.22, EI_out: 6.22}
      modes: {in_plane: 5, out_of_plane: 0, torsion: 0}

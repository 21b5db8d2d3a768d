# Lecture seed, "Planar robots with multiple flexible links" and its numerical examples:
# two flexible links in the x-y plane (joint axes along z); the lecture uses two bending
# modes per link, three here keep the first four coupled frequencies converged (0.5 %).
# Matched: the clamped-mass link frequencies f11=0.48, f12=1.8, f21=2.18, f22=15.9 Hz (horizontal plane, no gravity)
# (link 1 carries hub 2, link 2 and the payload). See docs/robot-description.md.
name: planar-2link-horizontal
description: planar two-link flexible arm (lecture seed examples)
gravity: [0.0, 0.0, -9.81]
actuator: torque
home: [0.0, 0.0]
joints:
  - name: shoulder
    dh: {alpha: 0.0}
    hub: {mass: 1.0, inertia: [0.0, 0.0, 0.01]}
    link:
      length: 0.5
      section: {shape: raw, rhoA: 1.0, EI_in: 1.006, EI_out: 1.006, h_in: 0.01, h_out: 0.01}
      modes: {in_plane: 3, out_of_plane: 0}
      damping: 0.0
  - name: elbow
    dh: {alpha: 0.0}
    hub: {mass: 1.0, inertia: [0.0, 0.0, 0.01541]}
    link:
      length: 0.5
      section: {shape: raw, rhoA: 1.0, EI_in: 1.981, EI_out: 1.981, h_in: 0.01, h_out: 0.01}
      modes: {in_plane: 3, out_of_plane: 0}
      damping: 0.0
      payload: {mass: 0.1339, inertia: [0.0, 0.0, 0.0]}

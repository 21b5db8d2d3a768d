# Lecture seed, "Planar robots with multiple flexible links" and its numerical examples:
# two flexible links, two bending modes each (the lecture's; they keep the first four
# coupled frequencies within 0.5 % of converged), in the x-y plane (joint axes along z).
# Matched: the clamped-mass link frequencies f11=1.4, f12=5.1, f21=5.3, f22=32.4 Hz (with gravity, vertical plane)
# (link 1 carries hub 2, link 2 and the payload). See docs/robot-description.md.
name: planar-2link
description: planar two-link flexible arm (lecture seed examples)
gravity: [0.0, -9.81, 0.0]
actuator: torque
home: [-1.5707963267948966, 0.0]
joints:
  - name: shoulder
    dh: {alpha: 0.0}
    hub: {mass: 1.0, inertia: [0.0, 0.0, 0.01]}
    link:
      length: 0.5
      section: {shape: raw, rhoA: 1.0, EI_in: 9.704, EI_out: 9.704, h_in: 0.01, h_out: 0.01}
      modes: {in_plane: 2, out_of_plane: 0}
      damping: 0.0
  - name: elbow
    dh: {alpha: 0.0}
    hub: {mass: 1.0, inertia: [0.0, 0.0, 0.05902]}
    link:
      length: 0.5
      section: {shape: raw, rhoA: 1.0, EI_in: 10.38, EI_out: 10.38, h_in: 0.01, h_out: 0.01}
      modes: {in_plane: 2, out_of_plane: 0}
      damping: 0.0
      payload: {mass: 0.1, inertia: [0.0, 0.0, 0.0005846]}

# A description file for your own arm: one vertical-plane flexible link on a servo,
# with a payload. `flexarm modes --robot examples/my_arm.yaml --pose 0.3`
# Schema: docs/robot-description.md
name: my-arm
description: aluminium tube on a speed-controlled servo, payload at the tip
gravity: [0.0, 0.0, -9.81]
actuator: servo
home: [0.3]
joints:
  - name: shoulder
    frame: {rpy: [1.5707963267948966, 0.0, 0.0]}   # joint axis horizontal (-y): the link moves in the vertical x-z plane
    hub: {mass: 0.5, inertia: [0.002, 0.002, 0.002]}
    motor: {rotor_inertia: 2.0e-5, gear_ratio: 30, velocity_gain: 40.0, torque_limit: 20.0}
    link:
      length: 0.8
      material: A2017
      section: {shape: tube, outer_diameter: 0.025, inner_diameter: 0.021}
      modes: {in_plane: 3, out_of_plane: 3, torsion: 1}
      damping: 0.02
      payload: {mass: 0.3, inertia: [0.0002, 0.0002, 0.0002]}

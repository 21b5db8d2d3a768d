# The paper's 2-link 3-DOF spatial flexible arm (Maeno et al., Gifu University).
# Geometry: DH table (paper Table 2, FK eq. 3.12). Sections, masses and motor data are
# our estimates and calibration (see docs/robot-description.md, "gifu-3dof calibration").
name: gifu-3dof
description: 2-link 3-DOF spatial flexible manipulator (paper seed, sections 2-3)
gravity: [0.0, 0.0, -9.81]
actuator: servo
# speed-control servo amplifiers with a PI velocity loop (Kv, Ki): the integral holds the
# gravity load, so an outer P position loop has no static droop (a P velocity loop would
# let gravity pull joint 2 down by g/(Kv Kp), about 0.09 rad with Kv = 60)
# calibrated once with `flexarm calibrate` to the operated arm of the paper
# (examples/gifu-3dof_targets.yaml: 3 and 7 Hz under the servos + P loop, the sag of
# Fig. 4a); free: joint 3's hub mass, the tip weight, link 1's width within bar tolerance
# (docs/robot-description.md, "gifu-3dof calibration"). The servo gains, which the paper
# does not state, are the first guess (Kv = 60, 60, 30 N m s/rad, Ki = 600, 600, 300 N m/rad).
# rest pose: rigid tip at the paper's circle centre (0, 0.8, 0.5) m, eq. 3.13 (theta3 = +acos)
home: [1.5707963267948966, -0.036780310, 1.189571350]
joints:
  - name: joint1            # twist about the vertical axis
    dh: {alpha: 1.5707963267948966, d: 0.0}
    hub: {mass: 0.0, inertia: [0.02, 0.02, 0.02]}
    motor: {rotor_inertia: 1.0e-5, gear_ratio: 50, velocity_gain: 60.0, velocity_integral_gain: 600.0,
            torque_limit: 30.0}
  - name: joint2            # shoulder elevation
    dh: {alpha: 0.0, d: 0.0}
    hub: {mass: 0.0, inertia: [0.001, 0.001, 0.001]}
    counterweight: {mass: 3.0, distance: 0.12}
    motor: {rotor_inertia: 1.0e-5, gear_ratio: 50, velocity_gain: 60.0, velocity_integral_gain: 600.0,
            torque_limit: 30.0}
    link:
      length: 0.569
      material: SUS304
      section: {shape: rectangle, height: 0.020, width: 0.0068}   # 20 x 6.5 mm flat bar (+5 %)
      modes: {in_plane: 3, out_of_plane: 3, torsion: 1}
      damping: 0.01
  - name: joint3            # elbow elevation
    dh: {alpha: 0.0, d: 0.0}
    hub: {mass: 0.5, inertia: [0.001, 0.001, 0.001]}
    counterweight: {mass: 1.0, distance: 0.10}
    motor: {rotor_inertia: 1.0e-5, gear_ratio: 50, velocity_gain: 30.0, velocity_integral_gain: 300.0,
            torque_limit: 15.0}
    link:
      length: 0.57
      material: A2017
      section: {shape: rectangle, height: 0.016, width: 0.011}    # 16 x 11 mm bar
      modes: {in_plane: 3, out_of_plane: 3, torsion: 1}
      damping: 0.01
      payload: {mass: 0.402, inertia: [0.0001, 0.0001, 0.0001]}   # the tip weight

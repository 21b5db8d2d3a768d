"""The paper's arm (gifu-3dof): modes, sag and a linear model at the circle centre.

Run: python examples/arm_modes.py
"""

from flexarm.dynamics import circle_centre_pose, load_model


def main() -> None:
    arm = load_model("gifu-3dof")
    pose = circle_centre_pose(arm)  # IK of the tip at (0, 0.8, 0.5) m
    modes = arm.modal_analysis(pose)
    print("frequencies [Hz]:", modes.frequencies_hz.round(3))
    q = arm.join(pose, arm.static_deflection(pose))
    print("tip with gravity sag [m]:", arm.tip_position(q))
    print("root strains [-]:", arm.root_strains(q))
    lin = arm.linearize(pose, outputs=("tip",))  # velocity commands -> tip, control.StateSpace
    print("linear model:", lin.nstates, "states,", lin.ninputs, "inputs,", lin.noutputs, "outputs")


if __name__ == "__main__":
    main()

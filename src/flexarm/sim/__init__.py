"""Simulation: the arm simulator and its integrators, the plant protocol, sensors, the
sampled-data loop and the rig (arm + sensors + reference wired once)."""

"""Simulation: integrators, the plant protocol, sensors, actuators and the sampled-data loop."""

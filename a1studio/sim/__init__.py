"""The embedded MuJoCo simulation of the A1: physics, payload, pushes, terrain, simulated worlds."""

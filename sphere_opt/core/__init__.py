"""Paths, torque profiles, problems and the quantities measured on a motion."""

"""Sim-to-real tooling: the RGB-D camera model and the tracker of the stick's painted end."""

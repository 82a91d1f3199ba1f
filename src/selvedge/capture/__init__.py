"""Photometric stereo: lights, capture folders, solvers, integration, quality."""

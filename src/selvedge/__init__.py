"""Selvedge: a virtual textile catalogue built on photometric stereo."""

__version__ = "0.1.0"

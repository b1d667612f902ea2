"""Synthetic figures and captures with known answers."""

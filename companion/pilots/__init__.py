"""Synthetic pilots (the expert that makes the demonstrations)."""

"""Render passes: one module per technique of the lecture."""

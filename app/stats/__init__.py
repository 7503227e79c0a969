"""Statistics of the tilt-table alignment (thesis VI.D, VII.B, VIII)."""

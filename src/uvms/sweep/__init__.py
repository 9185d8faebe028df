"""uvms.sweep (under construction)."""

"""uvms.sim (under construction)."""

"""uvms.scenarios (under construction)."""

"""uvms.fuzzy (under construction)."""

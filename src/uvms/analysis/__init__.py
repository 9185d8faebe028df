"""uvms.analysis (under construction)."""

"""uvms.model (under construction)."""

"""uvms.control (under construction)."""

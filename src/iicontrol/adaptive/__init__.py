"""Tools shared by the adaptive laws of both plants (projection, L1 norms)."""

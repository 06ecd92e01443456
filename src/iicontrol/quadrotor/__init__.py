"""The quadrotor: plant, references, outer loop, inner loops and observers (thesis ch. 4-7)."""

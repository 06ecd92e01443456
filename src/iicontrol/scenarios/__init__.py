"""Scenario files, their validation, signals (uncertainty, noise, disturbances) and the registry."""

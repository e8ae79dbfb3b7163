"""Bridges between rynn and other frameworks (each imported on demand, never by `import rynn`).

lerobot: evaluate a LeRobot policy trained with `lerobot-train` on a rynn-recorded dataset with `rynn-eval`.
"""

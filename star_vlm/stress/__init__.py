"""Stress sweeps: one parameter at a time, audit metrics (and optionally a model's) at each point.

Entry point: `star_vlm.stress.run.run_stress` (the `star-vlm stress` command).
"""

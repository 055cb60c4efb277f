"""Sim-to-real comparison: the same statistics, by the pipeline's own code, on two nuScenes-format datasets.

Entry point: `star_vlm.compare.run.run_compare` (the `star-vlm compare` command).
"""

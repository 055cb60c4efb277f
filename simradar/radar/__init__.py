"""Analytic Continental ARS 408-21 style 2D Doppler radar: scatterers, line of sight, detection, exact Doppler,
artefacts (noise, clutter, multipath ghosts, under-body returns) and the nuScenes pcd fields."""

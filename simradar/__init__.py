"""simradar: highway-env traffic lifted to 3D, a pinhole camera and an analytic Doppler radar with exact truth,
written as a nuScenes dataset. Never imports star_vlm."""

__version__ = "0.1.0"
SCHEMA_VERSION = 1

"""star_vlm: the STAR-VLM pipeline (radar-supervised spatiotemporal VLM training) for real nuScenes and simulated
exports alike, with audits against simulator truth. The pipeline reads only files on disk; it never imports simradar."""

__version__ = "0.1.0"
SCHEMA_VERSION = 1

"""Experiments only a simulator with exact truth can run (`star-vlm experiment NAME`)."""

"""Baselines scored by the same scorer as the VLM: each returns {QA id: answer text in the paper's template}."""

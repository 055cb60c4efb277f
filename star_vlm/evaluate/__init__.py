"""Evaluation: QA/prediction files, answer parsing, STAR-Bench metrics, TADBench scoring, batched generation.

Only `generate` needs torch; the rest runs without a model."""

"""QA records of STAR-Bench: templates, markers, focal unification, splits, images and the JSONL writer."""

"""Which visual input does a trained model's motion answer use? Its answers on the same records with the marker
crops as trained, with gray crops (what is at the pixel hidden), and with the keyframe crop in place of the earlier
frame's (the motion between the two frames removed).

    .venv/bin/python scripts/ablate_inputs.py [--model runs/default/model/final] [--qa runs/default/qa_eval_subset.jsonl]
        [--source radar] [--n 300]

Needs a model trained with marker crops (`data.marker_crop_px`). Prints, per input, the share answered 'moving',
the accuracy against the records' labels and the agreement with the answers on the inputs as trained.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from star_vlm.evaluate.generate import _trained_data_settings, generate
from star_vlm.evaluate.records import read_qa
from star_vlm.models.loading import load_model, set_determinism
from star_vlm.models.processor import set_pixel_budget
from star_vlm.models.visual import VisualEncoder, VisualOptions

ORIGINAL_CUT = VisualEncoder._cut


def gray_crops(self, record, decoded):
    return [np.full_like(c, 128) for c in ORIGINAL_CUT(self, record, decoded)]


def keyframe_crop_twice(self, record, decoded):
    crops = ORIGINAL_CUT(self, record, decoded)
    return [crops[-1]] * len(crops)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="runs/default/model/final")
    parser.add_argument("--qa", default="runs/default/qa_eval_subset.jsonl")
    parser.add_argument("--source", default="radar")
    parser.add_argument("--n", type=int, default=300)
    args = parser.parse_args()
    model_dir = Path(args.model)
    trained = _trained_data_settings(model_dir)
    set_determinism(2)
    model, processor = load_model(model_dir, torch.device("cpu"))
    set_pixel_budget(processor, trained["min_pixels"], trained["max_pixels"])
    options = VisualOptions.of(trained)
    if not options.marker_crop_px:
        raise SystemExit(f"{model_dir}: trained without marker crops (data.marker_crop_px 0): nothing to ablate")
    records = [r for r in read_qa(args.qa) if r.task == "motion" and r.source == args.source]
    records = [records[i] for i in np.random.default_rng(0).permutation(len(records))[:args.n]]
    labels = np.array([r.label == "moving" for r in records])
    answers = {}
    for name, cut in (("as trained", ORIGINAL_CUT), ("gray crops", gray_crops),
                      ("keyframe crop twice (no motion)", keyframe_crop_twice)):
        VisualEncoder._cut = cut
        text = generate(model, processor, records, 32, 16, options=options)
        answers[name] = np.array(["moving" in text[r.id] for r in records])
    VisualEncoder._cut = ORIGINAL_CUT
    print(f"{len(records)} {args.source} motion records of {args.qa}, {labels.mean():.0%} labelled moving")
    for name, moving in answers.items():
        print(f"{name:32s} answered moving {moving.mean():.0%}, accuracy {(moving == labels).mean():.3f}, "
              f"agreement with 'as trained' {(moving == answers['as trained']).mean():.2f}")


if __name__ == "__main__":
    main()

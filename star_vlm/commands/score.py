"""`star-vlm score --qa FILE.jsonl --pred PRED.jsonl --out OUT`: metrics.json from any model's answers (no model)."""
from __future__ import annotations

import argparse

HELP = "score a predictions JSONL against QA records (and optionally exact truth); no model needed"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    inputs = parser.add_mutually_exclusive_group(required=True)
    inputs.add_argument("--qa", action="append", help="STAR-Bench QA JSONL file (repeatable)")
    inputs.add_argument("--tad", help="TADBench records (JSON list or JSONL: question, options, answer, scene_token, "
                                      "sample_token): Exact VQA / MCQ accuracy -> tad_metrics.json")
    parser.add_argument("--pred", required=True, help='predictions JSONL: {"id": ..., "prediction": "..."}')
    parser.add_argument("--out", required=True, help="output dir (metrics.json)")
    parser.add_argument("--split", default="eval", help="records of this split ('all' for every split)")
    parser.add_argument("--source", default="all", help="radar | anno | ego | all")
    parser.add_argument("--truth", default=None, help="JSON {id: exact value} to score against truth too")
    parser.add_argument("--allow-missing", action="store_true",
                        help="count QA records without a prediction as unparseable instead of failing")


def _score_tad(args: argparse.Namespace) -> int:
    from pathlib import Path

    from star_vlm.errors import StarVLMError
    from star_vlm.evaluate.records import read_predictions
    from star_vlm.evaluate.tadbench import read_tad, score_tad
    from star_vlm.jsonio import write_json

    records = read_tad(args.tad)
    predictions = read_predictions(args.pred)
    unknown = sorted(set(predictions) - {r.id for r in records})
    if unknown:
        raise StarVLMError(f"{args.pred}: {len(unknown)} id(s) not in {args.tad}, e.g. {unknown[:3]}")
    metrics = score_tad(records, predictions)
    metrics["score"] = {"tad_file": args.tad, "predictions": args.pred}
    write_json(Path(args.out) / "tad_metrics.json", metrics)
    for kind in ("exact_vqa", "mcq"):
        if kind in metrics:
            m = metrics[kind]
            print(f"{kind:9s} n {m['n']:5d}  accuracy {m['accuracy']:.3f}  missing {m['n_missing']}")
    print(f"metrics (all numbers): {Path(args.out) / 'tad_metrics.json'}")
    return 0


def main(args: argparse.Namespace) -> int:
    if args.tad:
        return _score_tad(args)
    from pathlib import Path

    from star_vlm.errors import StarVLMError
    from star_vlm.evaluate.metrics import score
    from star_vlm.evaluate.summary import summary_table
    from star_vlm.evaluate.records import read_predictions, read_qa_files, read_truth, select_split
    from star_vlm.jsonio import write_json

    every = read_qa_files(args.qa)
    records = select_split(every, args.split, args.source)
    predictions = read_predictions(args.pred)
    known = {r.id for r in every}
    unknown = [k for k in predictions if k not in known]
    if unknown:
        raise StarVLMError(f"{args.pred}: {len(unknown)} id(s) not in the QA file(s), e.g. {unknown[:3]}")
    selected = {r.id for r in records}
    predictions = {k: v for k, v in predictions.items() if k in selected}
    truth = read_truth(args.truth) if args.truth else None
    metrics = score(records, predictions, truth, allow_missing=args.allow_missing)
    metrics["score"] = {"qa_files": args.qa, "predictions": args.pred, "split": args.split, "source": args.source}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "metrics.json", metrics)
    print(summary_table(metrics))
    print(f"metrics (all numbers): {Path(args.out) / 'metrics.json'}")
    return 0

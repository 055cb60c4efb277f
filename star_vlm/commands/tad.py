"""`star-vlm tad DATAROOT --version v1.0-sim --out OUT`: TAD-style ego-motion questions from simulator truth."""
from __future__ import annotations

import argparse

HELP = "write TADBench-format ego-motion questions (tad_vqa.jsonl, tad_mcq.jsonl) from a sim export's ego truth"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataroot", help="simradar export (needs DATAROOT/truth/VERSION/ego_motion.json)")
    parser.add_argument("--version", default="v1.0-sim", help="table folder (default: %(default)s)")
    parser.add_argument("--out", required=True, help="output dir (tad_vqa.jsonl, tad_mcq.jsonl, tad_summary.json)")
    parser.add_argument("--frames", type=int, default=3, help="CAM_FRONT frames per question, ending at the keyframe "
                                                              "(default: %(default)s)")
    parser.add_argument("--window-s", type=float, default=2.0, help="ego-motion window before each keyframe, s "
                                                                    "(default: %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the MCQ distractors (default: %(default)s)")
    parser.add_argument("--overwrite", action="store_true", help="replace the TAD files of a non-empty --out")


def main(args: argparse.Namespace) -> int:
    import json

    from star_vlm.evaluate.tad_sim import tad_records_from_dataset, write_tad
    from star_vlm.outdir import check_out

    check_out(args.out, args.overwrite, "TAD files")
    build = tad_records_from_dataset(args.dataroot, args.version, frames=args.frames, window_s=args.window_s,
                                     seed=args.seed)
    paths = write_tad(build, args.out)
    print(json.dumps({"records_per_file": build.summary["records_per_file"],
                      "phrase_counts": build.summary["phrase_counts"],
                      "skipped_by_reason": build.summary["skipped_by_reason"]}, indent=2))
    print(f"wrote {paths['vqa']}, {paths['mcq']}, {paths['summary']}")
    return 0

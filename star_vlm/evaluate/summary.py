"""A short plain-text table of a metrics.json (what `star-vlm eval` and `star-vlm score` print; the JSON is in
the file): one row per reference (label / truth), source and task."""
from __future__ import annotations

from typing import Any, Mapping

from star_vlm.evaluate.records import SOURCES, TASKS


def _f(value: Any, digits: int) -> str:
    return "N/A" if not isinstance(value, (int, float)) else f"{value:.{digits}f}"


def summary_table(metrics: Mapping[str, Any]) -> str:
    """Rows: reference, source, task, n, accuracy / balanced accuracy (motion) or MAE m/s / Spearman (velocities),
    N/A rate."""
    head = f"{'vs':6s} {'source':6s} {'task':16s} {'n':>6s} {'acc|MAE':>8s} {'bal|rho':>8s} {'N/A':>6s}"
    lines = [head, "-" * len(head)]
    for reference in ("label", "truth"):
        for source in SOURCES:
            for task in TASKS:
                m = metrics.get(reference, {}).get(source, {}).get(task)
                if not m:
                    continue
                main, second = (("accuracy", "balanced_accuracy") if task == "motion" else ("mae_mps", "spearman"))
                lines.append(f"{reference:6s} {source:6s} {task:16s} {m['n']:6d} {_f(m.get(main), 3):>8s} "
                             f"{_f(m.get(second), 3):>8s} {_f(m.get('na_rate'), 3):>6s}")
    return "\n".join(lines)

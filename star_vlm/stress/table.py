"""The markdown table of a stress sweep: one row per point, one column per audit metric."""
from __future__ import annotations


def _cell(value) -> str:
    return "n/a" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value)


def markdown_table(result: dict) -> str:
    p = result["parameter"]
    names = list(result["metric_names"])
    model_keys = sorted({k for row in result["points"] for k in (row.get("model_metrics") or {})
                         if isinstance(row["model_metrics"][k], (int, float))})
    header = [f"{p['name']} [{p['unit']}]", *result["metric_names"].values(), *(f"model {k}" for k in model_keys)]
    lines = [f"# Stress sweep: {p['name']} ({p['side']} side, `{p['key']}`)", "", p["description"] + ".", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in result["points"]:
        cells = [_cell(row["value"]), *(_cell(row["metrics"][n]) for n in names),
                 *(_cell((row.get("model_metrics") or {}).get(k)) for k in model_keys)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"![curves]({result['plot']})", ""]
    return "\n".join(lines)

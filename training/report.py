"""What ``seff-gym evaluate`` writes: the markdown table and the result files.

:func:`seff_gym.io.check_output_folder` runs before any work (a read-only, full or
unusable folder is a ``ValueError`` naming it, not a traceback after minutes of rollouts);
:func:`write_results` writes ``results.json``, ``summary.json``, ``episodes.json`` and
``results.md`` atomically (:mod:`seff_gym.io`); :func:`markdown_table` renders the table.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from seff_gym.io import atomic_write_text
from training.artifacts import env_short
from training.scoring import nan_mean

__all__ = ["write_results", "markdown_table"]

_TABLE_COLS: tuple[tuple[str, str, str], ...] = (
    ("return", "return", "{:.1f}"),
    ("rms_e_e_cm2", "RMS e_e [cm²]", "{:.1f}"),
    ("max_abs_e_e_cm2", "max e_e [cm²]", "{:.0f}"),
    ("rms_e_s", "RMS e_s", "{:.3f}"),
    ("mean_sun_projection", "Sun proj.", "{:.3f}"),
    ("effort_N2m2s", "effort [N²m²s]", "{:.2e}"),
    ("saturation_fraction", "sat.", "{:.2f}"),
    ("tumble_rate", "tumble", "{:.2f}"),
    ("torque_tv_per_s", "TV [N m/s]", "{:.2e}"),
    ("torque_hf_ratio", "HF", "{:.2f}"),
    ("mode_switches_per_s", "switch/s", "{:.2f}"),
)


def write_results(folder: str | Path, result: dict[str, Any]) -> list[Path]:
    """Write ``results.json``, ``summary.json``, ``episodes.json``, ``results.md`` and,
    under the full protocol, ``protocol_v2.json``.

    ``result`` is what :func:`training.evaluate.evaluate` returns (strict-JSON values).
    """
    folder = Path(folder)
    dump: dict[str, Any] = {"allow_nan": False, "indent": 1}
    written = [
        atomic_write_text(folder / "results.json", json.dumps(result["rows"], **dump) + "\n"),
        atomic_write_text(folder / "summary.json", json.dumps(result["summary"], **dump) + "\n"),
        atomic_write_text(folder / "episodes.json", json.dumps(result["episodes"], **dump) + "\n"),
        atomic_write_text(folder / "results.md", result["markdown"]),
    ]
    if result.get("protocol_v2") is not None:
        text = json.dumps(result["protocol_v2"], **dump) + "\n"
        written.append(atomic_write_text(folder / "protocol_v2.json", text))
    return written


def _fmt(fmt: str, v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return fmt.format(v)


def _is_learned(row: dict[str, Any]) -> bool:
    return row["seed"] is not None


def markdown_table(
    rows: list[dict[str, Any]], summary: dict[str, Any], notes: list[str] | None = None
) -> str:
    """Markdown: per env, one line per policy (learned agents: mean [95 % CI] over seeds),
    then the paper-case RMS e_e per row."""
    lines: list[str] = []
    for env_id in dict.fromkeys(r["env"] for r in rows):
        lines.append(f"### {env_short(env_id)}\n")
        head = ["policy", "seeds"] + [c[1] for c in _TABLE_COLS] + ["paper RMS e_e"]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join(["---"] * len(head)) + "|")
        for policy, entry in summary.get(env_id, {}).items():
            prow = [r for r in rows if r["env"] == env_id and r["policy"] == policy]
            learned = _is_learned(prow[0])
            cells = [policy, str(entry["n_seeds"]) if learned else "-"]
            for key, _, fmt in _TABLE_COLS:
                s = entry[key]
                text = _fmt(fmt, s["mean"])
                if learned and len(prow) > 1 and s["ci95"][0] is not None and text != "-":
                    text += f" [{_fmt(fmt, s['ci95'][0])}, {_fmt(fmt, s['ci95'][1])}]"
                cells.append(text)
            cells.append(_fmt("{:.1f}", nan_mean([r["paper_case_rms_e_e_cm2"] for r in prow])))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    n_eps = rows[0]["episodes"] if rows else 0
    lines.append(
        f"Means over {n_eps} episodes (the paper's case + {max(n_eps - 1, 0)} seeded random "
        "references and initial attitudes); learned agents: mean over training seeds "
        "[95 % stratified-bootstrap CI]. TV = torque total variation per second (headline "
        "chattering metric); HF = share of torque energy above 2 Hz."
    )
    for note in notes or []:
        lines.append(f"\n> note: {note}")
    return "\n".join(lines) + "\n"

"""The ``inspect`` metrics of several runs side by side (``formation-ctrl compare``), with
each run's difference to the first (docs/recording.md, "compare").

The table is markdown, to paste into a paper or a pull request; ``--json`` gives the same
numbers to a program.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from formation_ctrl.recording.metrics import SUMMARY_KEYS, show_value, summarize
from formation_ctrl.recording.text import escaped

if TYPE_CHECKING:
    from formation_ctrl.recording.reader import RecordingData


def run_label(data: RecordingData) -> str:
    """A run's name in a table or a legend: scenario, controller (when recorded), seed."""
    parts = [data.scenario]
    if "controller" in data.extra:
        parts.append(data.extra["controller"])
    if "seed" in data.extra:
        parts.append(f"seed {data.extra['seed']}")
    return " / ".join(parts)


def run_labels(runs: list[RecordingData]) -> list[str]:
    """``run_label`` of each run; the file name added where two labels would be the same."""
    labels = [run_label(data) for data in runs]
    return [
        f"{label} ({data.path.name})" if labels.count(label) > 1 else label
        for label, data in zip(labels, runs, strict=True)
    ]


def _difference(value: object, first: object) -> float | None:
    """value - first for two numbers (not flags), else None."""
    numbers = (int, float)
    if isinstance(value, bool) or isinstance(first, bool):
        return None
    if isinstance(value, numbers) and isinstance(first, numbers):
        return value - first
    return None


@dataclass(frozen=True)
class Comparison:
    """Runs side by side: their ``labels``, ``paths``, ``summaries`` (``SUMMARY_KEYS``), and
    ``differences[key][k]`` = run k's value - the first run's (None where not numbers)."""

    labels: list[str]
    paths: list[str]
    summaries: list[dict]
    differences: dict[str, list[float | None]]

    def to_json(self) -> dict:
        return {
            "runs": [
                {"label": label, "path": path, "summary": summary}
                for label, path, summary in zip(
                    self.labels, self.paths, self.summaries, strict=True
                )
            ],
            "differences": self.differences,
        }

    def markdown(self) -> str:
        """A markdown table: a row per metric; a column per run, numbered (1), (2), …, and
        one per later run with its difference to the first, ``(k) - (1)`` (``-`` where
        undefined); the runs' labels, from recordings made elsewhere, escaped (``escaped``)."""
        runs = [f"({k}) {escaped(label)}" for k, label in enumerate(self.labels, start=1)]
        header = ["metric", *runs, *[f"({k}) - (1)" for k in range(2, len(runs) + 1)]]
        rows = []
        for key in SUMMARY_KEYS:
            values = [show_value(summary[key]) for summary in self.summaries]
            deltas = [_show_difference(d) for d in self.differences[key][1:]]
            rows.append([key, *values, *deltas])
        lines = [header, ["---"] + ["---:"] * (len(header) - 1), *rows]
        return "\n".join(
            "| " + " | ".join(cell.replace("|", "\\|") for cell in line) + " |" for line in lines
        )


def _show_difference(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:+.6g}"


def compare(runs: list[RecordingData]) -> Comparison:
    """The comparison of ``runs`` (two or more recordings read back)."""
    summaries = [summarize(data) for data in runs]
    differences = {
        key: [_difference(s[key], summaries[0][key]) for s in summaries] for key in SUMMARY_KEYS
    }
    return Comparison(run_labels(runs), [str(data.path) for data in runs], summaries, differences)

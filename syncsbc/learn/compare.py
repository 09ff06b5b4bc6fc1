"""Architecture comparison: train every registered model on one dataset, score each on the test split.

Writes ``comparison.json`` (all metrics and settings), ``comparison.md`` (a table) and ``comparison.png``
(grouped bars of accuracy, macro F1, Brier and ECE per architecture, like the paper's figure).
"""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from .checkpoint import Checkpoint, save_checkpoint
from .dataset import Dataset
from .evaluate import ECE_BINS, evaluate
from .inference import Classifier
from .models import ARCHITECTURES, parameter_count
from .train import TrainCallbacks, TrainConfig, train

METRIC_COLUMNS = ("accuracy", "macro_f1", "brier", "ece")


def compare_models(
    ds: Dataset,
    base: TrainConfig,
    archs: Sequence[str] = tuple(ARCHITECTURES),
    *,
    streams: Iterable[int] | None = None,
    test_streams: Iterable[int] | None = None,
    out_dir: str | Path | None = None,
    callbacks_for: Callable[[str], TrainCallbacks | None] = lambda arch: None,
) -> list[dict[str, Any]]:
    """One row per architecture: its metrics on the test split, parameter count, epochs and throughput.

    With ``out_dir``, each trained checkpoint is saved there as ``<arch>.pt`` next to the report files.
    """
    rows = []
    keep = None if streams is None else list(streams)
    test_keep = keep if test_streams is None else list(test_streams)
    for arch in archs:
        res = train(ds, replace(base, arch=arch), streams=keep, callbacks=callbacks_for(arch))
        m = evaluate(Classifier(Checkpoint(res.model, res.header)), ds, "test", streams=test_keep)
        if out_dir is not None:
            save_checkpoint(Path(out_dir) / f"{arch}.pt", res.model, res.header)
        rows.append({
            "arch": arch,
            "parameters": parameter_count(res.model),
            "best_epoch": res.best_epoch,
            "epochs_run": len(res.history),
            "train_windows_per_s": res.train_windows_per_s,
            **m.as_dict(),
        })
    if out_dir is not None:
        write_comparison(rows, base, out_dir)
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a Markdown table (best value of each metric in bold)."""
    best = {
        "accuracy": max(r["accuracy"] for r in rows), "macro_f1": max(r["macro_f1"] for r in rows),
        "brier": min(r["brier"] for r in rows), "ece": min(r["ece"] for r in rows),
    }
    lines = [
        f"| arch | parameters | accuracy | macro F1 | Brier | ECE ({ECE_BINS} bins) | test windows | best epoch |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        cells = [f"**{r[k]:.4f}**" if r[k] == best[k] else f"{r[k]:.4f}" for k in METRIC_COLUMNS]
        lines.append(f"| {r['arch']} | {r['parameters']:,} | " + " | ".join(cells)
                     + f" | {r['windows']} | {r['best_epoch']} |")
    return "\n".join(lines) + "\n"


def write_comparison(rows: list[dict[str, Any]], base: TrainConfig, out_dir: str | Path) -> Path:
    """Write comparison.json, comparison.md and comparison.png into ``out_dir``; return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "comparison.json").write_text(json.dumps({"config": asdict(base), "rows": rows}, indent=2) + "\n")
    (out / "comparison.md").write_text(markdown_table(rows))
    fig, ax = plt.subplots(figsize=(8, 3.6))
    x = np.arange(len(rows))
    w = 0.2
    labels = ("accuracy", "macro F1", "Brier", f"ECE ({ECE_BINS} bins)")
    for j, (key, label) in enumerate(zip(METRIC_COLUMNS, labels)):
        ax.bar(x + (j - 1.5) * w, [r[key] for r in rows], w, label=label)
    ax.set_xticks(x, [r["arch"].upper() for r in rows])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score (accuracy, F1 up; Brier, ECE down)")
    ax.legend(ncol=4, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 1.15))
    fig.tight_layout()
    fig.savefig(out / "comparison.png", dpi=120)
    plt.close(fig)
    return out

"""Architecture comparison: train every registered model on one dataset, score each on the test split.

Writes ``comparison.json`` (all metrics and settings, one row per architecture and training seed, and their
per-architecture mean and standard deviation), ``comparison.md`` (a table) and ``comparison.png`` (grouped
bars of accuracy, macro F1, Brier and ECE per architecture, like the paper's figure, with error bars over seeds).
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
from .train import TrainCallbacks, TrainConfig, dataset_digest, train

METRIC_COLUMNS = ("accuracy", "macro_f1", "brier", "ece")
#: metrics where lower is better (the others: higher)
LOWER_IS_BETTER = ("brier", "ece")
RUNS_DIR = "runs"


def _run_key(base: TrainConfig, arch: str, seed: int, digest: str) -> dict[str, Any]:
    """What a stored run must match to be reused: the training settings, the architecture, seed and data."""
    return {"config": asdict(replace(base, arch=arch, seed=seed)), "dataset_sha256_16": digest}


def _stored_run(out_dir: Path | None, name: str, key: dict[str, Any]) -> dict[str, Any] | None:
    if out_dir is None:
        return None
    path = out_dir / RUNS_DIR / f"{name}.json"
    if not path.exists():
        return None
    stored = json.loads(path.read_text())
    return stored["row"] if stored.get("key") == key else None


def compare_models(
    ds: Dataset,
    base: TrainConfig,
    archs: Sequence[str] = tuple(ARCHITECTURES),
    *,
    seeds: Sequence[int] | None = None,
    arch_options: dict[str, dict[str, Any]] | None = None,
    streams: Iterable[int] | None = None,
    test_streams: Iterable[int] | None = None,
    out_dir: str | Path | None = None,
    callbacks_for: Callable[[str], TrainCallbacks | None] = lambda arch: None,
) -> list[dict[str, Any]]:
    """One row per architecture and training seed: its metrics on the test split, parameter count, epochs
    and throughput. ``seeds`` defaults to ``[base.seed]``; ``arch_options`` adds model options for one
    architecture only (``{"tcn": {"pool": "valid"}}``).

    With ``out_dir``, each trained checkpoint is saved there (``<arch>.pt`` for one seed, else
    ``<arch>-seed<N>.pt``) and each row in ``runs/<arch>-seed<N>.json``; a row stored there with the same
    settings and dataset is reused instead of retrained, so an interrupted comparison resumes, and two
    processes given disjoint ``archs`` may share one ``out_dir`` (the last one's report holds what both stored).
    """
    seeds = [base.seed] if seeds is None else list(seeds)
    out = None if out_dir is None else Path(out_dir)
    digest = dataset_digest(ds)
    rows = []
    keep = None if streams is None else list(streams)
    test_keep = keep if test_streams is None else list(test_streams)
    configs = {arch: replace(base, arch=arch, model_options={**base.model_options, **(arch_options or {}).get(arch, {})})
               for arch in ARCHITECTURES}
    for arch in archs:
        for seed in seeds:
            name = f"{arch}-seed{seed}"
            key = _run_key(configs[arch], arch, seed, digest)
            row = _stored_run(out, name, key)
            if row is None:
                res = train(ds, replace(configs[arch], seed=seed), streams=keep, callbacks=callbacks_for(arch))
                m = evaluate(Classifier(Checkpoint(res.model, res.header)), ds, "test", streams=test_keep)
                row = {
                    "arch": arch, "seed": seed,
                    "parameters": parameter_count(res.model),
                    "best_epoch": res.best_epoch,
                    "epochs_run": len(res.history),
                    "train_windows_per_s": res.train_windows_per_s,
                    **m.as_dict(),
                }
                if out is not None:
                    save_checkpoint(out / (f"{arch}.pt" if len(seeds) == 1 else f"{name}.pt"), res.model, res.header)
                    (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
                    (out / RUNS_DIR / f"{name}.json").write_text(json.dumps({"key": key, "row": row}, indent=2) + "\n")
            rows.append(row)
    if out is not None:
        rows_all = _all_stored(out, configs, digest, archs, seeds, rows)
        write_comparison(rows_all, base, out)
    return rows


def _all_stored(out: Path, configs: dict[str, TrainConfig], digest: str, archs: Sequence[str], seeds: Sequence[int],
                rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """This call's rows plus matching rows other processes stored in ``out`` for other architectures."""
    have = {(r["arch"], r["seed"]) for r in rows}
    extra = []
    for arch in ARCHITECTURES:
        if arch in archs:
            continue
        for seed in seeds:
            row = _stored_run(out, f"{arch}-seed{seed}", _run_key(configs[arch], arch, seed, digest))
            if row is not None and (arch, seed) not in have:
                extra.append(row)
    return rows + extra


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per architecture (first-seen order): n seeds, and mean and sample standard deviation of each metric
    (sd 0 for one seed); parameters and test windows as trained."""
    import statistics

    out = []
    for arch in dict.fromkeys(r["arch"] for r in rows):
        mine = [r for r in rows if r["arch"] == arch]
        s: dict[str, Any] = {"arch": arch, "n": len(mine), "seeds": [r.get("seed") for r in mine],
                             "parameters": mine[0]["parameters"], "windows": mine[0]["windows"]}
        for k in (*METRIC_COLUMNS, "best_epoch", "train_windows_per_s"):
            vals = [float(r[k]) for r in mine]
            s[k] = statistics.fmean(vals)
            s[f"{k}_sd"] = statistics.stdev(vals) if len(vals) > 1 else 0.0
        out.append(s)
    return out


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The comparison as a Markdown table: one line per architecture, the mean over its seeds and, with
    more than one seed, the sample standard deviation (best mean of each metric in bold)."""
    summary = summarise(rows)
    best = {k: (min if k in LOWER_IS_BETTER else max)(s[k] for s in summary) for k in METRIC_COLUMNS}
    seeded = any(s["n"] > 1 for s in summary)
    lines = [
        f"| arch | parameters | {'seeds | ' if seeded else ''}accuracy | macro F1 | Brier | ECE ({ECE_BINS} bins) "
        "| test windows | best epoch |",
        "|---|---:|" + ("---:|" if seeded else "") + "---:|---:|---:|---:|---:|---:|",
    ]
    for s in summary:
        def cell(k: str) -> str:
            text = f"{s[k]:.4f}" + (f" ± {s[k + '_sd']:.4f}" if seeded else "")
            return f"**{text}**" if s[k] == best[k] else text

        epoch = f"{s['best_epoch']:.1f}" if seeded else f"{s['best_epoch']:.0f}"
        lines.append(f"| {s['arch']} | {s['parameters']:,} | " + (f"{s['n']} | " if seeded else "")
                     + " | ".join(cell(k) for k in METRIC_COLUMNS) + f" | {s['windows']} | {epoch} |")
    return "\n".join(lines) + "\n"


def write_comparison(rows: list[dict[str, Any]], base: TrainConfig, out_dir: str | Path) -> Path:
    """Write comparison.json, comparison.md and comparison.png into ``out_dir``; return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise(rows)
    (out / "comparison.json").write_text(json.dumps({"config": asdict(base), "rows": rows, "summary": summary},
                                                    indent=2) + "\n")
    (out / "comparison.md").write_text(markdown_table(rows))
    fig, ax = plt.subplots(figsize=(8, 3.6))
    x = np.arange(len(summary))
    w = 0.2
    labels = ("accuracy", "macro F1", "Brier", f"ECE ({ECE_BINS} bins)")
    for j, (key, label) in enumerate(zip(METRIC_COLUMNS, labels)):
        sd = [s[f"{key}_sd"] for s in summary]
        ax.bar(x + (j - 1.5) * w, [s[key] for s in summary], w, label=label,
               yerr=sd if any(sd) else None, capsize=2)
    ax.set_xticks(x, [s["arch"].upper() for s in summary])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score (accuracy, F1 up; Brier, ECE down)")
    ax.legend(ncol=4, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 1.15))
    fig.tight_layout()
    fig.savefig(out / "comparison.png", dpi=120)
    plt.close(fig)
    return out

"""``syncsbc datagen | train | evaluate | compare-models``: the swarm behavior classifier's workflow."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..errors import UserError


def _progress(console: Console) -> Progress:
    return Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=False,
    )


class _RichTraining:
    """TrainCallbacks drawing an epoch bar and a batch bar."""

    def __init__(self, progress: Progress, label: str):
        self.p = progress
        self.label = label
        self.epochs = None
        self.batches = None

    def epoch_start(self, epoch: int, epochs: int, batches: int) -> None:
        if self.epochs is None:
            self.epochs = self.p.add_task(f"{self.label} epochs", total=epochs, info="")
            self.batches = self.p.add_task(f"{self.label} batches", total=batches, info="")
        self.p.reset(self.batches, total=batches, info="")

    def batch_end(self, epoch: int, batch: int, loss: float) -> None:
        self.p.update(self.batches, completed=batch, info=f"loss {loss:.4f}")

    def epoch_end(self, epoch: int, stats: dict) -> None:
        self.p.update(self.epochs, completed=epoch,
                      info=f"val loss {stats['val_loss']:.4f} acc {stats['val_accuracy']:.3f}")


def _csv(text: str | None) -> list[str] | None:
    return [t.strip() for t in text.split(",") if t.strip()] if text else None


def _stream_filter(ds, controllers: list[str] | None, robots: list[int] | None,
                   variants_only: bool = False) -> list[int] | None:
    """Stream ids whose controller base name / swarm size is listed, optionally only variants (None: all)."""
    if controllers is None and robots is None and not variants_only:
        return None
    keep = []
    for i, rec in enumerate(ds.manifest.get("streams", [])):
        if controllers is not None and str(rec.get("base_controller", rec.get("controller"))).upper() not in \
                {c.upper() for c in controllers}:
            continue
        if robots is not None and rec.get("n_robots") not in robots:
            continue
        if variants_only and not rec.get("variant"):
            continue
        keep.append(i)
    if not keep:
        raise UserError("no stream of the dataset matches the --controllers / --robots / --variants-only filter",
                        source="dataset")
    return keep


def _ints(text: str | None, name: str) -> list[int] | None:
    try:
        return [int(v) for v in _csv(text)] if text else None
    except ValueError:
        raise UserError(f"{text!r} is not a comma-separated list of integers", source=name) from None


def register(app: typer.Typer) -> None:
    @app.command("datagen")
    def datagen(
        out: Path = typer.Argument(..., help="Dataset directory to write (streams.npz + manifest.json)."),
        controllers: str = typer.Option("C1,C2,C3,D1,D2,D3,A1,A2,A3", help="Known controller ids, comma-separated."),
        seeds: str = typer.Option("0,1,2", help="Seeds (initial conditions), comma-separated."),
        robots: str = typer.Option("8", help="Swarm sizes, comma-separated."),
        duration: float = typer.Option(300.0, "--duration", help="Simulated seconds per episode."),
        variants: int = typer.Option(0, help="Seeded parameter variants per controller, in addition to it."),
        variant_scale: float = typer.Option(0.1, help="Relative size of a variant's parameter perturbation."),
        settle: float = typer.Option(0.0, "--settle", help="Extra seconds skipped after t_GT."),
        min_start: float = typer.Option(20.0, "--min-start", help="Never keep samples before this time, seconds."),
        unconverged: str = typer.Option("skip", help="Episodes without t_GT: 'skip' or 'keep' (from --min-start)."),
        scenario: Path = typer.Option(None, help="Base scenario file (default: built-in defaults)."),
        set_: list[str] = typer.Option([], "--set", help="Scenario override key.path=value (repeatable)."),
    ) -> None:
        """Run controller rollouts and write a labelled, split ToF dataset."""
        from ..pipeline.episodes import DatagenConfig, generate

        cfg = DatagenConfig(
            controllers=_csv(controllers) or [], seeds=_ints(seeds, "--seeds") or [],
            robots=_ints(robots, "--robots") or [], duration_s=duration, variants=variants,
            variant_scale=variant_scale, settle_s=settle, min_start_s=min_start, unconverged=unconverged,
            scenario=str(scenario) if scenario else None, overrides=list(set_),
        )
        console = Console()
        with _progress(console) as p:
            task = p.add_task("episodes", total=cfg.episode_count(), info="")
            ds = generate(cfg, on_episode=lambda done, info: p.update(task, completed=done, info=info))
        from ..learn.dataset import save_dataset

        save_dataset(ds, out)
        kept = sum(1 for e in ds.manifest["episodes"] if e["kept"])
        console.print(f"[green]wrote[/] {out}: {kept}/{len(ds.manifest['episodes'])} episodes kept, "
                      f"{len(ds.manifest['streams'])} streams, split samples "
                      + ", ".join(f"{k} {v['samples']}" for k, v in ds.manifest["split_sizes"].items()),
                      highlight=False, soft_wrap=True)

    @app.command("train")
    def train_cmd(
        data: Path = typer.Argument(..., help="Dataset directory from 'syncsbc datagen'."),
        arch: str = typer.Option("tcn", help="Architecture: tcn, gru, lstm, rnn, cnn, transformer."),
        epochs: int = typer.Option(30, min=1, help="Most epochs (early stopping may end sooner)."),
        batch_size: int = typer.Option(64, min=1, help="Windows per training batch."),
        lr: float = typer.Option(1e-3, help="Adam learning rate."),
        seed: int = typer.Option(0, help="Seed for weights, dropout and batch order."),
        width: int = typer.Option(128, min=1, help="Filters / hidden size / model dimension."),
        window: int = typer.Option(600, min=1, help="Window length T, samples."),
        stride: int = typer.Option(30, min=1, help="Samples between windows (inference and validation)."),
        train_stride: int = typer.Option(None, min=1, help="Samples between training windows (default: --stride)."),
        patience: int = typer.Option(5, min=1, help="Epochs without validation improvement before stopping."),
        controllers: str = typer.Option(None, help="Train only on these controllers' streams (comma-separated)."),
        robots: str = typer.Option(None, help="Train only on these swarm sizes (comma-separated)."),
        out: Path = typer.Option(..., "--out", help="Checkpoint to write (.pt, or .safetensors)."),
    ) -> None:
        """Train a classifier with early stopping on the validation split."""
        from ..learn.checkpoint import save_checkpoint
        from ..learn.dataset import load_dataset
        from ..learn.models import ARCHITECTURES
        from ..learn.train import TrainConfig, train

        if arch not in ARCHITECTURES:
            raise UserError(f"unknown architecture {arch!r}; expected one of {', '.join(ARCHITECTURES)}",
                            source="--arch")
        ds = load_dataset(data)
        keep = _stream_filter(ds, _csv(controllers), _ints(robots, "--robots"))
        cfg = TrainConfig(arch=arch, width=width, window=window, stride=stride, epochs=epochs,
                          batch_size=batch_size, lr=lr, patience=patience, seed=seed, train_stride=train_stride)
        console = Console()
        with _progress(console) as p:
            res = train(ds, cfg, streams=keep, callbacks=_RichTraining(p, arch))
        save_checkpoint(out, res.model, res.header)
        best = res.history[res.best_epoch - 1]
        console.print(f"[green]wrote[/] {out}: best epoch {res.best_epoch}, val accuracy {best['val_accuracy']:.4f}, "
                      f"{res.train_windows_per_s:.0f} training windows/s", highlight=False, soft_wrap=True)

    @app.command("evaluate")
    def evaluate_cmd(
        model: str = typer.Argument(..., help="Checkpoint path, or 'builtin'."),
        data: Path = typer.Argument(..., help="Dataset directory."),
        split: str = typer.Option("test", help="Split to score: train, val, test, or all (a dataset never trained on)."),
        stride: int = typer.Option(None, help="Window stride, samples (default: the checkpoint's)."),
        controllers: str = typer.Option(None, help="Score only these controllers' streams."),
        robots: str = typer.Option(None, help="Score only these swarm sizes."),
        variants_only: bool = typer.Option(False, "--variants-only", help="Score only seeded controller variants."),
        json_out: Path = typer.Option(None, "--json", help="Also write the metrics as JSON here."),
    ) -> None:
        """Accuracy, macro F1, Brier, ECE (15 bins) and the confusion matrix on one split."""
        from rich.table import Table

        from ..core.classes import CLASSES
        from ..learn.dataset import SPLITS, load_dataset
        from ..learn.evaluate import ECE_BINS, evaluate
        from ..learn.inference import load_classifier

        if split not in (*SPLITS, "all"):
            raise UserError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}, all", source="--split")
        clf = load_classifier(model)
        ds = load_dataset(data)
        if abs(ds.sample_rate_hz - clf.sample_rate_hz) > 0.05 * clf.sample_rate_hz:
            raise UserError(f"dataset sampled at {ds.sample_rate_hz:g} Hz, model trained at "
                            f"{clf.sample_rate_hz:g} Hz", source=str(data))
        m = evaluate(clf, ds, split, stride=stride,
                     streams=_stream_filter(ds, _csv(controllers), _ints(robots, "--robots"), variants_only))
        console = Console()
        console.print(f"{split}: {m.windows} windows of {clf.window} samples  accuracy {m.accuracy:.4f}  "
                      f"macro F1 {m.macro_f1:.4f}  Brier {m.brier:.4f}  ECE({ECE_BINS} bins) {m.ece:.4f}",
                      highlight=False, soft_wrap=True)
        table = Table(title="confusion (rows true, columns predicted)")
        table.add_column("")
        for c in CLASSES:
            table.add_column(c, justify="right")
        for c, row in zip(CLASSES, m.confusion):
            table.add_row(c, *map(str, row))
        console.print(table)
        if json_out:
            json_out.write_text(json.dumps({"model": model, "data": str(data), "split": split, **m.as_dict()},
                                           indent=2) + "\n")

    @app.command("compare-models")
    def compare_cmd(
        data: Path = typer.Argument(..., help="Dataset directory."),
        out: Path = typer.Option(Path("compare-models"), "--out", help="Directory for the table, chart, checkpoints."),
        archs: str = typer.Option("tcn,gru,lstm,rnn,cnn,transformer", help="Architectures, comma-separated."),
        epochs: int = typer.Option(30, min=1), batch_size: int = typer.Option(64, min=1),
        lr: float = typer.Option(1e-3), seed: int = typer.Option(0), width: int = typer.Option(128, min=1),
        window: int = typer.Option(600, min=1), stride: int = typer.Option(30, min=1),
        train_stride: int = typer.Option(None, min=1), patience: int = typer.Option(5, min=1),
    ) -> None:
        """Train every architecture on DATA; write comparison.md, comparison.json and comparison.png."""
        from ..learn.compare import compare_models, markdown_table
        from ..learn.dataset import load_dataset
        from ..learn.models import ARCHITECTURES
        from ..learn.train import TrainConfig

        names = _csv(archs) or []
        bad = [a for a in names if a not in ARCHITECTURES]
        if bad or not names:
            raise UserError(f"unknown architecture(s) {bad}; expected {', '.join(ARCHITECTURES)}", source="--archs")
        ds = load_dataset(data)
        base = TrainConfig(width=width, window=window, stride=stride, epochs=epochs, batch_size=batch_size, lr=lr,
                           patience=patience, seed=seed, train_stride=train_stride)
        console = Console()
        with _progress(console) as p:
            rows = compare_models(ds, base, names, out_dir=out, callbacks_for=lambda a: _RichTraining(p, a))
        console.print(markdown_table(rows), highlight=False, soft_wrap=True)
        console.print(f"[green]wrote[/] {out}/comparison.md, comparison.json, comparison.png", highlight=False, soft_wrap=True)

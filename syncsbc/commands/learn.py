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


def _span(text: str | None, name: str, cast=float) -> tuple | None:
    """``LOW:HIGH`` (or one value, LOW = HIGH) -> (low, high); None for no text."""
    if not text:
        return None
    parts = text.split(":")
    try:
        if len(parts) in (1, 2):
            return (cast(parts[0]), cast(parts[-1]))
    except ValueError:
        pass
    raise UserError(f"{text!r} is not a range LOW:HIGH", source=name)


def _ints(text: str | None, name: str) -> list[int] | None:
    try:
        return [int(v) for v in _csv(text)] if text else None
    except ValueError:
        raise UserError(f"{text!r} is not a comma-separated list of integers", source=name) from None


def _groups(clf, ds, split: str, stride: int | None, keep: list[int] | None, key: str) -> list[dict]:
    """Metrics per value of stream record ``key`` (streams without windows in the split are left out)."""
    from ..learn.evaluate import evaluate

    recs = ds.manifest.get("streams", [])
    ids = range(len(recs)) if keep is None else keep
    if not any(key in recs[i] for i in ids):
        held = ", ".join(sorted(recs[0])) if recs else "nothing"
        raise UserError(f"no stream record has the key {key!r}; records hold {held}", source="--group-by")
    by: dict = {}
    for i in ids:
        by.setdefault(json.dumps(recs[i].get(key)), []).append(i)
    out = []
    def order(kv):
        v = json.loads(kv[0])
        number = isinstance(v, (int, float)) and not isinstance(v, bool)
        return (v is None, not number, v if number else 0, kv[0])

    for value, streams in sorted(by.items(), key=order):
        if not len(ds.windows(split, clf.window, stride or clf.stride, streams)[1]):
            continue
        m = evaluate(clf, ds, split, stride=stride, streams=streams)
        out.append({key: json.loads(value), "streams": len(streams), "windows": m.windows, "accuracy": m.accuracy,
                    "macro_f1": m.macro_f1, "confusion": m.confusion})
    return out


def _conditions(clf, model: str, path: Path, *, stride, controllers, seeds, duration, only, out, cache=None) -> None:
    """``syncsbc evaluate MODEL --conditions FILE``: the generalisation table (syncsbc.pipeline.generalisation)."""
    from rich.table import Table

    from ..pipeline.generalisation import episode_count, load_conditions, run_condition, write_table

    held = load_conditions(path)
    if only:
        unknown = sorted(set(only) - {h.name for h in held})
        if unknown:
            raise UserError(f"no condition named {unknown}; the file lists {', '.join(h.name for h in held)}",
                            source="--only")
        held = [h for h in held if h.name in only]
    opts = {"seeds": seeds, "duration_s": duration, "controllers": controllers}
    console = Console()
    results = []
    with _progress(console) as p:
        total = p.add_task("conditions", total=len(held), info="")
        for i, h in enumerate(held):
            eps = p.add_task(f"  {h.name}", total=episode_count(h, **opts), info="")
            results.append(run_condition(clf, h, stride=stride, **opts, cache_dir=cache,
                                         on_episode=lambda done, info, t=eps: p.update(t, completed=done, info=info)))
            p.update(total, completed=i + 1, info=f"{h.name}: {results[-1].accuracy:.4f}")
    table = Table(title=f"generalisation of {model} ({path})")
    for col in ("condition", "episodes kept", "windows", "accuracy", "macro F1", "target", ""):
        table.add_column(col, justify="left" if col == "condition" else "right")
    for r in results:
        table.add_row(r.name, f"{r.kept}/{r.episodes}", str(r.windows), f"{r.accuracy:.4f}", f"{r.macro_f1:.4f}",
                      f">= {r.target:g}", r.verdict())
    console.print(table)
    short = [r.name for r in results if not r.met]
    console.print(f"{len(results) - len(short)}/{len(results)} conditions meet their target"
                  + (f"; short: {', '.join(short)}" if short else ""), highlight=False, soft_wrap=True)
    if out:
        write_table(results, out, {"model": model, "conditions_file": str(path), "stride": stride, "seeds": seeds,
                                   "duration_s": duration, "controllers": controllers})
        console.print(f"[green]wrote[/] {out}", highlight=False, soft_wrap=True)


def register(app: typer.Typer) -> None:
    @app.command("datagen")
    def datagen(
        out: Path = typer.Argument(..., help="Dataset directory to write (streams.npz + manifest.json)."),
        controllers: str = typer.Option("C1,C2,C3,D1,D2,D3,A1,A2,A3", help="Known controller ids, comma-separated."),
        seeds: str = typer.Option("0,1,2", help="Seeds (initial conditions), comma-separated."),
        robots: str = typer.Option("8", help="Swarm sizes, comma-separated, or a range LOW:HIGH drawn per episode."),
        duration: float = typer.Option(300.0, "--duration", help="Simulated seconds per episode."),
        variants: int = typer.Option(0, help="Seeded parameter variants per controller, in addition to it."),
        variant_scale: float = typer.Option(0.1, help="Relative size of a variant's parameter perturbation."),
        variant_seed: int = typer.Option(0, help="Seed of the variants' perturbations (the generalisation "
                                         "benchmark's variants use 0: train on another to hold them out)."),
        settle: float = typer.Option(0.0, "--settle", help="Extra seconds skipped after t_GT."),
        min_start: float = typer.Option(20.0, "--min-start", help="Never keep samples before this time, seconds."),
        unconverged: str = typer.Option("skip", help="Episodes without t_GT: 'skip' or 'keep' (from --min-start)."),
        scenario: Path = typer.Option(None, help="Base scenario file (default: built-in defaults)."),
        set_: list[str] = typer.Option([], "--set", help="Scenario override key.path=value (repeatable)."),
        arena_width: str = typer.Option(None, "--arena-width",
                                        help="Arena width range LOW:HIGH, metres, drawn per episode."),
        aspect: str = typer.Option(None, "--aspect", help="Arena aspect (width / height) range LOW:HIGH, drawn per "
                                   "episode (with the base width when --arena-width is not given)."),
        placement: str = typer.Option("scenario", help="Placement: scenario (the base's), grid, random, or both "
                                      "(drawn per episode)."),
        noise: str = typer.Option(None, "--noise", help="sensor.noise_frac range LOW:HIGH, drawn per episode."),
        condition_seed: int = typer.Option(0, help="Seed of the per-episode condition draws."),
    ) -> None:
        """Run controller rollouts and write a labelled, split ToF dataset."""
        from ..pipeline.episodes import DatagenConfig, generate

        ranged = ":" in robots
        cfg = DatagenConfig(
            controllers=_csv(controllers) or [], seeds=_ints(seeds, "--seeds") or [],
            robots=[] if ranged else _ints(robots, "--robots") or [],
            robot_range=_span(robots, "--robots", int) if ranged else None, duration_s=duration,
            variants=variants, variant_scale=variant_scale, variant_seed=variant_seed, settle_s=settle,
            min_start_s=min_start, unconverged=unconverged, scenario=str(scenario) if scenario else None, overrides=list(set_),
            arena_width_m=_span(arena_width, "--arena-width"), aspect=_span(aspect, "--aspect"),
            placement=placement, noise_frac=_span(noise, "--noise"), condition_seed=condition_seed,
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
        pool: str = typer.Option("all", help="TCN pooling: all (every window position, the paper's) or valid "
                                 "(only positions whose receptive field lies inside the window: exact streaming)."),
        out: Path = typer.Option(..., "--out", help="Checkpoint to write (.pt, or .safetensors)."),
    ) -> None:
        """Train a classifier with early stopping on the validation split; a dataset that records its
        conditions also gets the model card OUT.json beside the checkpoint (its training ranges)."""
        from ..learn.checkpoint import save_checkpoint
        from ..learn.dataset import load_dataset
        from ..learn.models import ARCHITECTURES
        from ..learn.train import TrainConfig, train

        if arch not in ARCHITECTURES:
            raise UserError(f"unknown architecture {arch!r}; expected one of {', '.join(ARCHITECTURES)}",
                            source="--arch")
        from ..learn.models import TCN_POOLS

        if pool not in TCN_POOLS:
            raise UserError(f"unknown pooling {pool!r}; expected one of {', '.join(TCN_POOLS)}", source="--pool")
        if pool != "all" and arch != "tcn":
            raise UserError(f"--pool {pool} is a TCN option, not one of {arch!r}", source="--pool")
        ds = load_dataset(data)
        keep = _stream_filter(ds, _csv(controllers), _ints(robots, "--robots"))
        cfg = TrainConfig(arch=arch, width=width, window=window, stride=stride, epochs=epochs,
                          batch_size=batch_size, lr=lr, patience=patience, seed=seed, train_stride=train_stride,
                          model_options={} if pool == "all" else {"pool": pool})
        console = Console()
        with _progress(console) as p:
            res = train(ds, cfg, streams=keep, callbacks=_RichTraining(p, arch))
        from ..learn.card import write_card

        save_checkpoint(out, res.model, res.header)
        card = write_card(out, ds.manifest, window, keep)
        best = res.history[res.best_epoch - 1]
        console.print(f"[green]wrote[/] {out}{f' and its card {card}' if card else ''}: best epoch {res.best_epoch}, "
                      f"val accuracy {best['val_accuracy']:.4f}, {res.train_windows_per_s:.0f} training windows/s",
                      highlight=False, soft_wrap=True)

    @app.command("evaluate")
    def evaluate_cmd(
        model: str = typer.Argument(..., help="Checkpoint path, or 'builtin'."),
        data: Path = typer.Argument(None, help="Dataset directory (not with --conditions)."),
        split: str = typer.Option("test", help="Split to score: train, val, test, or all (a dataset never trained on)."),
        stride: int = typer.Option(None, help="Window stride, samples (default: the checkpoint's, or the "
                                   "conditions file's)."),
        controllers: str = typer.Option(None, help="Score only these controllers' streams."),
        robots: str = typer.Option(None, help="Score only these swarm sizes."),
        variants_only: bool = typer.Option(False, "--variants-only", help="Score only seeded controller variants."),
        json_out: Path = typer.Option(None, "--json", help="Also write the metrics as JSON here."),
        group_by: str = typer.Option(None, "--group-by", help="Also score per value of this stream record key "
                                     "(e.g. n_robots, placement, arena_w_m, controller)."),
        conditions: Path = typer.Option(None, "--conditions", help="Generalisation benchmark: a YAML of held-out "
                                        "conditions (e.g. scenarios/conditions/generalisation.yaml), each simulated "
                                        "afresh and scored."),
        seeds: str = typer.Option(None, help="With --conditions: episode seeds for every condition (comma-separated)."),
        duration: float = typer.Option(None, "--duration", help="With --conditions: simulated seconds per episode."),
        only: str = typer.Option(None, help="With --conditions: run only these conditions (names, comma-separated)."),
        out: Path = typer.Option(None, "--out", help="With --conditions: write the table here (.csv, else JSON)."),
        episodes_cache: Path = typer.Option(None, "--episodes-cache", help="With --conditions: keep the simulated "
                                            "episodes in this directory and reuse them when the same condition is "
                                            "asked again (to score several models on the same episodes)."),
    ) -> None:
        """Accuracy, macro F1, Brier, ECE (15 bins) and the confusion matrix on one split; or, with
        --conditions, accuracy and macro F1 per held-out condition against its target."""
        from ..learn.inference import load_classifier

        if conditions is not None:
            if data is not None or robots or variants_only or json_out or group_by or split != "test":
                raise UserError("--conditions simulates its own episodes: give no DATA, --split, --robots, "
                                "--variants-only, --group-by or --json (the table goes to --out)",
                                source="--conditions")
            _conditions(load_classifier(model), model, conditions, stride=stride, controllers=_csv(controllers),
                        seeds=_ints(seeds, "--seeds"), duration=duration, only=_csv(only), out=out,
                        cache=episodes_cache)
            return
        if data is None:
            raise UserError("give a dataset directory DATA, or --conditions FILE", source="evaluate")
        if seeds or duration is not None or only or out or episodes_cache:
            raise UserError("--seeds, --duration, --only, --out and --episodes-cache go with --conditions",
                            source="evaluate")
        from rich.table import Table

        from ..core.classes import CLASSES
        from ..learn.dataset import SPLITS, load_dataset
        from ..learn.evaluate import ECE_BINS, evaluate

        if split not in (*SPLITS, "all"):
            raise UserError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}, all", source="--split")
        clf = load_classifier(model)
        ds = load_dataset(data)
        if abs(ds.sample_rate_hz - clf.sample_rate_hz) > 0.05 * clf.sample_rate_hz:
            raise UserError(f"dataset sampled at {ds.sample_rate_hz:g} Hz, model trained at "
                            f"{clf.sample_rate_hz:g} Hz", source=str(data))
        keep = _stream_filter(ds, _csv(controllers), _ints(robots, "--robots"), variants_only)
        m = evaluate(clf, ds, split, stride=stride, streams=keep)
        groups = _groups(clf, ds, split, stride, keep, group_by) if group_by else None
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
        if groups:
            gt = Table(title=f"per {group_by}")
            for col in (group_by, "windows", "accuracy", "macro F1"):
                gt.add_column(col, justify="right")
            for g in groups:
                gt.add_row(str(g[group_by]), str(g["windows"]), f"{g['accuracy']:.4f}", f"{g['macro_f1']:.4f}")
            console.print(gt)
        if json_out:
            body = {"model": model, "data": str(data), "split": split, **m.as_dict()}
            if groups:
                body["groups"] = groups
            json_out.write_text(json.dumps(body, indent=2) + "\n")

    @app.command("compare-models")
    def compare_cmd(
        data: Path = typer.Argument(..., help="Dataset directory."),
        out: Path = typer.Option(Path("compare-models"), "--out", help="Directory for the table, chart, checkpoints."),
        archs: str = typer.Option("tcn,gru,lstm,rnn,cnn,transformer", help="Architectures, comma-separated."),
        epochs: int = typer.Option(30, min=1), batch_size: int = typer.Option(64, min=1),
        lr: float = typer.Option(1e-3), seed: int = typer.Option(0), width: int = typer.Option(128, min=1),
        window: int = typer.Option(600, min=1), stride: int = typer.Option(30, min=1),
        train_stride: int = typer.Option(None, min=1), patience: int = typer.Option(5, min=1),
        seeds: str = typer.Option(None, help="Training seeds, comma-separated (default: --seed); the table gives "
                                  "each metric's mean and standard deviation over them."),
        pool: str = typer.Option("all", help="The TCN's pooling: all or valid (see 'syncsbc train')."),
    ) -> None:
        """Train every architecture on DATA; write comparison.md, comparison.json and comparison.png.
        Runs already stored in OUT/runs with the same settings and data are reused (a comparison resumes)."""
        from ..learn.compare import compare_models
        from ..learn.dataset import load_dataset
        from ..learn.models import ARCHITECTURES
        from ..learn.train import TrainConfig

        names = _csv(archs) or []
        bad = [a for a in names if a not in ARCHITECTURES]
        if bad or not names:
            raise UserError(f"unknown architecture(s) {bad}; expected {', '.join(ARCHITECTURES)}", source="--archs")
        from ..learn.models import TCN_POOLS

        if pool not in TCN_POOLS:
            raise UserError(f"unknown pooling {pool!r}; expected one of {', '.join(TCN_POOLS)}", source="--pool")
        seed_list = _ints(seeds, "--seeds") if seeds else [seed]
        if not seed_list or len(set(seed_list)) != len(seed_list):
            raise UserError(f"--seeds {seeds!r} must name distinct integers", source="--seeds")
        ds = load_dataset(data)
        base = TrainConfig(width=width, window=window, stride=stride, epochs=epochs, batch_size=batch_size, lr=lr,
                           patience=patience, seed=seed_list[0], train_stride=train_stride)
        console = Console()
        with _progress(console) as p:
            rows = compare_models(ds, base, names, seeds=seed_list, out_dir=out,
                                  arch_options={} if pool == "all" else {"tcn": {"pool": pool}},
                                  callbacks_for=lambda a: _RichTraining(p, a))
        report = (out / "comparison.md").read_text()
        console.print(report, highlight=False, soft_wrap=True)
        console.print(f"[green]wrote[/] {out}/comparison.md, comparison.json, comparison.png", highlight=False, soft_wrap=True)

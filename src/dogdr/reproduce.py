"""One-command reproduction: the paper's protocol, every method, a report folder.

:func:`run` loads (or simulates) a dataset, builds the protocol's split — and, for the
robustness ablation, K random re-splits with fixed seeds —, fits every method on its
split (MB-DDR's Weinberg gain on the calibration trajectory, DL1/DL2 on the training
trajectories), estimates every test trajectory and scores it. The report folder holds:

```
OUT/
  report.html       self-contained (figures embedded): tables, figures, configuration
  results.md        the paper's table layout, the paper's numbers beside ours
  results.json      one object per split x recording x method x alignment
  run.json          configuration, seeds, versions, timing, failures
  run-config.json   the configuration this folder belongs to (a rerun must match it)
  figures/          one PNG per test trajectory of the paper's split, summary.png
  models/SPLIT/     fitted models (MB-DDR's k as JSON, DL model folders)
  results/SPLIT/    one JSON per recording x method (metrics, or the error)
  tracks/SPLIT/     the estimated tracks (CSV)
```

Robust to interruption: every file is written atomically, and a rerun with the same
configuration reuses every model and result already in the folder, so an interrupted run
continues where it stopped and gives the same numbers. A method that fails on one
trajectory (or fails to fit) is recorded with its error and reported; the others go on.
"""

from __future__ import annotations

import base64
import html
import json
import logging
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.figure import Figure
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from dogdr.data import Recording, Track
from dogdr.errors import DataError
from dogdr.evaluation import result_row, without_ground_truth
from dogdr.io._atomic import atomic_write_text
from dogdr.metrics import Alignment, TrajectoryMetrics, evaluate_track
from dogdr.paper import PAPER_ADE_M, PAPER_ALIGNMENT, PAPER_PRMSE_M, paper_value
from dogdr.protocol import DOGMOTION, Protocol
from dogdr.report import METHOD_LABELS, markdown_table, save_figure, track_figure

logger = logging.getLogger("dogdr")
Dataset = Literal["dogmotion", "grandtour", "sim"]
Preset = Literal["quick", "fast", "paper"]
QUICK_EPOCHS = 8
FORMAT_VERSION = 1


@dataclass(frozen=True)
class ReproduceConfig:
    """What to run. ``sim_*`` describe the simulated dataset of ``dataset="sim"`` (the demo).

    Attributes:
        dataset: "dogmotion", "grandtour" (needs ``mapping``) or "sim".
        out: the report folder.
        data: the dataset folder (not for "sim").
        mapping: paper number → recording CSV (grandtour; dogmotion's is built in).
        preset: DL training: "quick" (fast preset, 8 epochs), "fast" or "paper".
        methods: the methods to run.
        alignments: alignment modes scored; the first one draws the figures.
        seed: training seed; re-split k uses seed + k.
        resplits: K random train/test re-splits for the robustness ablation.
        epochs: override the preset's epochs.
        with_extras: add the dataset's extra recordings (DogMotion traj2, traj5) to training.
        sim_count, sim_duration_s, sim_seed: the simulated dataset.
    """

    dataset: Dataset
    out: Path
    data: Path | None = None
    mapping: Path | None = None
    preset: Preset = "fast"
    methods: tuple[str, ...] = ("ins", "mb", "dl1", "dl2")
    alignments: tuple[Alignment, ...] = ("start", "endpoint")
    seed: int = 0
    resplits: int = 0
    epochs: int | None = None
    with_extras: bool = False
    sim_count: int = 8
    sim_duration_s: float = 60.0
    sim_seed: int = 7

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["out"] = str(self.out)
        out["data"] = None if self.data is None else str(self.data)
        out["mapping"] = None if self.mapping is None else str(self.mapping)
        return out

    def train_config(self, method: str) -> Any:
        from dogdr.nn.train import TrainConfig

        preset = "fast" if self.preset == "quick" else self.preset
        config = TrainConfig.preset(preset, method)  # type: ignore[arg-type]
        epochs = self.epochs or (QUICK_EPOCHS if self.preset == "quick" else None)
        config = config.with_overrides(seed=self.seed)
        return config if epochs is None else config.with_overrides(epochs=epochs)


@dataclass(frozen=True)
class Split:
    """Which recordings calibrate, train and test, under one name."""

    name: str
    calibration: tuple[str, ...]
    train: tuple[str, ...]
    test: tuple[str, ...]
    seed: int


@dataclass
class Outcome:
    """One (split, recording, method): metrics per alignment, or the error."""

    split: str
    recording: str
    method: str
    metrics: dict[str, TrajectoryMetrics] = field(default_factory=dict)
    error: str | None = None
    track_file: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


# --- datasets and splits -------------------------------------------------------------------


def dataset_protocol(config: ReproduceConfig, names: Sequence[str]) -> Protocol:
    """The protocol of the configured dataset (the simulator's: first trains and calibrates,
    the last quarter tests)."""
    if config.dataset == "dogmotion":
        return DOGMOTION
    if config.dataset == "grandtour":
        from dogdr.protocol import protocol

        return protocol("grandtour", config.mapping)
    n_test = max(1, len(names) // 4)
    numbers = list(range(1, len(names) + 1))
    return Protocol(
        name="sim", subject="dog", train=tuple(numbers[:-n_test]), test=tuple(numbers[-n_test:]),
        calibration=1, mapping=dict(zip(numbers, names, strict=True)),
    )


def load_recordings(config: ReproduceConfig) -> list[Recording]:
    if config.dataset == "sim":
        from dogdr.sim import simulate_dataset

        return simulate_dataset("dog", config.sim_count, seed=config.sim_seed,
                                duration_s=config.sim_duration_s)
    if config.data is None:
        raise DataError(f"the {config.dataset} dataset needs --data PATH", field="data")
    from dogdr.io import load

    return load(config.data)


def paper_split(spec: Protocol, recordings: Sequence[Recording], config: ReproduceConfig) -> Split:
    train = [r.name for r in spec.select(recordings, spec.train, "train")]
    if config.with_extras:
        present = {r.name for r in recordings}
        train += [name for name in spec.extra if name in present]
    return Split(
        name="paper",
        calibration=tuple(r.name for r in spec.select(recordings, [spec.calibration],
                                                      "calibration")),
        train=tuple(train),
        test=tuple(r.name for r in spec.select(recordings, spec.test, "test")),
        seed=config.seed,
    )


def resplit(paper: Split, k: int, seed: int) -> Split:
    """Re-split k: the paper's trajectories shuffled (seed + k), as many tests as the paper's,
    the calibration trajectory fixed and kept out of the tests."""
    pool = sorted((set(paper.train) | set(paper.test)) - set(paper.calibration))
    rng = np.random.default_rng(seed + 1000 + k)
    test = sorted(rng.choice(pool, size=min(len(paper.test), len(pool) - 1), replace=False))
    train = [name for name in paper.train + paper.test if name not in test]
    return Split(f"resplit-{k:02d}", paper.calibration, tuple(dict.fromkeys(train)),
                 tuple(test), seed + k)


# --- fitting, with the models kept in the report folder ------------------------------------


def fitted_estimator(
    method: str, split: Split, by_name: dict[str, Recording], config: ReproduceConfig
) -> Any:
    """The fitted estimator of ``method`` on ``split``, from the report folder when saved."""
    folder = config.out / "models" / split.name
    folder.mkdir(parents=True, exist_ok=True)
    if method in ("dl1", "dl2"):
        return _dl_estimator(method, split, by_name, config, folder / method)
    from dogdr.methods import create

    estimator = create(method)
    if method.startswith("mb"):
        return _mb_estimator(estimator, split, by_name, folder / f"{method}.json")
    return estimator.fit([by_name[n] for n in split.calibration])


def _mb_estimator(estimator: Any, split: Split, by_name: dict[str, Recording], path: Path) -> Any:
    if path.is_file():
        saved = json.loads(path.read_text(encoding="utf-8"))
        estimator.settings = replace(estimator.settings, weinberg_k=float(saved["weinberg_k"]))
        return estimator
    estimator.fit([by_name[n] for n in split.calibration])
    atomic_write_text(path, json.dumps({"weinberg_k": estimator.settings.weinberg_k,
                                        "calibration": list(split.calibration)}) + "\n")
    return estimator


def _dl_estimator(
    method: str, split: Split, by_name: dict[str, Recording], config: ReproduceConfig,
    folder: Path,
) -> Any:
    from dogdr.methods.dl import DlEstimator, DlModel, train_model
    from dogdr.nn.checkpoint import MANIFEST

    if (folder / MANIFEST).is_file():
        return DlEstimator(method, model=DlModel.load(folder, method))  # type: ignore[arg-type]
    train_config = config.train_config(method).with_overrides(seed=split.seed)
    model = train_model(method, [by_name[n] for n in split.train], train_config)  # type: ignore[arg-type]
    model.save(folder)
    return DlEstimator(method, model=model)  # type: ignore[arg-type]


# --- estimating, with every result kept -----------------------------------------------------


def outcome(
    split: Split, recording: Recording, method: str, estimator: Any, config: ReproduceConfig
) -> Outcome:
    """The scored estimate of one test recording, from the report folder when saved."""
    path = config.out / "results" / split.name / f"{recording.name}__{method}.json"
    saved = _read_outcome(path, config.alignments)
    if saved is not None:
        return saved
    result = Outcome(split.name, recording.name, method)
    try:
        if estimator is None:
            raise RuntimeError("the method could not be fitted (see its fit error)")
        track = estimator.estimate(without_ground_truth(recording))
        assert recording.ground_truth is not None
        result.metrics = {
            mode: evaluate_track(track, recording.ground_truth, alignment=mode)
            for mode in config.alignments
        }
        result.track_file = _save_track(config.out, split, recording.name, method, track)
    except Exception as exc:  # one failure must not lose the other trajectories
        result.error = f"{type(exc).__name__}: {exc}"
        logger.warning("%s on %s (%s) failed: %s", method, recording.name, split.name,
                       result.error)
    _write_outcome(path, result)
    return result


def _save_track(out: Path, split: Split, name: str, method: str, track: Track) -> str:
    from dogdr.io.export import write_track_csv

    relative = Path("tracks") / split.name / f"{name}__{method}.csv"
    (out / relative).parent.mkdir(parents=True, exist_ok=True)
    write_track_csv(track, out / relative)
    return str(relative)


def _write_outcome(path: Path, result: Outcome) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    body = {
        "version": FORMAT_VERSION,
        "split": result.split,
        "recording": result.recording,
        "method": result.method,
        "error": result.error,
        "track": result.track_file,
        "metrics": {mode: m.to_json() for mode, m in result.metrics.items()},
    }
    atomic_write_text(path, json.dumps(body, indent=1, allow_nan=False) + "\n")


def _read_outcome(path: Path, alignments: Sequence[str]) -> Outcome | None:
    if not path.is_file():
        return None
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        logger.warning("%s: unreadable saved result (%s); computing it again", path, exc)
        return None
    if not isinstance(body, dict) or body.get("version") != FORMAT_VERSION:
        return None
    result = Outcome(body["split"], body["recording"], body["method"], error=body["error"],
                     track_file=body.get("track"))
    if result.error is None:
        if not set(alignments) <= set(body["metrics"]):
            return None
        result.metrics = {m: TrajectoryMetrics.from_json(body["metrics"][m]) for m in alignments}
    return result


# --- the run --------------------------------------------------------------------------------


@dataclass
class Run:
    """Everything a run produced, for the report writers."""

    config: ReproduceConfig
    splits: list[Split]
    outcomes: list[Outcome]
    fit_errors: dict[tuple[str, str], str]
    timing_s: dict[str, float]
    paper_numbers: dict[str, int]
    truths: dict[str, Track]
    missing: list[str]


def run(config: ReproduceConfig, *, progress: bool = True) -> Run:
    """Run the protocol (module docstring) and write the report folder."""
    started = time.perf_counter()
    config.out.mkdir(parents=True, exist_ok=True)
    claim_folder(config)
    if config.dataset != "sim":
        dataset_protocol(config, [])  # a missing mapping fails before any loading
    recordings = load_recordings(config)
    spec = dataset_protocol(config, [r.name for r in recordings])
    by_name = {r.name: r for r in recordings}
    paper = paper_split(spec, recordings, config)
    if not paper.test:
        raise DataError("no test trajectory of the protocol is in the dataset", field="data")
    splits = [paper] + [resplit(paper, k, config.seed) for k in range(1, config.resplits + 1)]
    timing: dict[str, float] = {"load_s": time.perf_counter() - started}
    outcomes: list[Outcome] = []
    fit_errors: dict[tuple[str, str], str] = {}
    total = sum(len(s.test) for s in splits) * len(config.methods)
    with _progress(progress, total) as step:
        for split in splits:
            for method in config.methods:
                fit_started = time.perf_counter()
                try:
                    estimator = fitted_estimator(method, split, by_name, config)
                except Exception as exc:
                    estimator = None
                    fit_errors[(split.name, method)] = f"{type(exc).__name__}: {exc}"
                    logger.warning("fitting %s on %s failed: %s", method, split.name, exc)
                    logger.debug(traceback.format_exc())
                timing[f"fit_{split.name}_{method}_s"] = time.perf_counter() - fit_started
                for name in split.test:
                    outcomes.append(outcome(split, by_name[name], method, estimator, config))
                    step(f"{split.name}: {method} on {name}")
    timing["total_s"] = time.perf_counter() - started
    numbers = {name: number for number, name in spec.mapping.items()}
    expected = [n for n in spec.train + spec.test if n not in spec.mapping
                or spec.mapping[n] not in by_name]
    result = Run(config, splits, outcomes, fit_errors, timing, numbers,
                 {r.name: r.ground_truth for r in recordings if r.ground_truth is not None},
                 [str(n) for n in expected])
    write_report(result)
    return result


CONFIG_FILE = "run-config.json"


def claim_folder(config: ReproduceConfig) -> None:
    """Mark ``out`` as this configuration's; a folder of another configuration is refused,
    because its saved models and results would be reused for the wrong run."""
    path = config.out / CONFIG_FILE
    current = json.loads(json.dumps(config.to_json()))
    for leftover in config.out.rglob(".*.tmp"):  # an interrupted atomic write's temporary
        leftover.unlink(missing_ok=True)
    if path.is_file():
        previous = json.loads(path.read_text(encoding="utf-8"))
        if previous != current:
            changed = sorted(k for k in current if previous.get(k) != current[k])
            raise DataError(
                f"this report folder holds a run with another configuration ({', '.join(changed)}"
                " differ): use another --out, or delete the folder to start over",
                source=str(config.out),
            )
        return
    atomic_write_text(path, json.dumps(current, indent=2) + "\n")


class _progress:
    """A rich progress bar over the estimates (silent when ``enabled`` is False)."""

    def __init__(self, enabled: bool, total: int) -> None:
        self.enabled, self.total = enabled, total
        self.bar: Progress | None = None

    def __enter__(self) -> Callable[[str], None]:
        if not self.enabled:
            return lambda _: None
        self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn())
        self.bar.__enter__()
        task = self.bar.add_task("reproducing", total=self.total)
        bar = self.bar
        return lambda text: bar.update(task, advance=1, description=text)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


# --- the report -----------------------------------------------------------------------------


def _label(method: str) -> str:
    return METHOD_LABELS.get(method, method)


def _name(run_: Run, recording: str) -> str:
    number = run_.paper_numbers.get(recording)
    return recording if number is None or run_.config.dataset == "sim" else (
        f"{recording} ({number})"
    )


def _means(outcomes: Sequence[Outcome], method: str, mode: str) -> tuple[float, float] | None:
    chosen = [o for o in outcomes if o.method == method and o.ok]
    if not chosen:
        return None
    return (float(np.mean([o.metrics[mode].prmse_m for o in chosen])),
            float(np.mean([o.metrics[mode].ade_m for o in chosen])))


def result_rows(run_: Run) -> list[dict[str, Any]]:
    return [
        {"split": o.split, **result_row(o.recording, o.method, m)}
        for o in run_.outcomes
        for m in o.metrics.values()
    ]


def paper_table(run_: Run, mode: str) -> list[list[str]]:
    """Rows of the paper's layout: a row per test trajectory, PRMSE and ADE per method."""
    paper = [o for o in run_.outcomes if o.split == "paper"]
    methods = run_.config.methods
    header = ["Trajectory"] + [f"{_label(m)} {w}" for m in methods
                               for w in ("PRMSE [m]", "ADE [m]")]
    rows = [header]
    for name in run_.splits[0].test:
        cells = [_name(run_, name)]
        for method in methods:
            o = next(x for x in paper if x.recording == name and x.method == method)
            cells += (["failed", "failed"] if not o.ok else
                      [f"{o.metrics[mode].prmse_m:.2f}", f"{o.metrics[mode].ade_m:.2f}"])
        rows.append(cells)
    mean_row = ["**mean (ours)**"]
    paper_row = [f"the paper ({PAPER_ALIGNMENT})"]
    for method in methods:
        means = _means(paper, method, mode)
        mean_row += ["—", "—"] if means is None else [f"**{means[0]:.2f}**", f"**{means[1]:.2f}**"]
        paper_row += [_paper_cell(PAPER_PRMSE_M, run_.config.dataset, method),
                      _paper_cell(PAPER_ADE_M, run_.config.dataset, method)]
    rows.append(mean_row)
    if run_.config.dataset != "sim":
        rows.append(paper_row)
    return rows


def _paper_cell(table: dict[tuple[str, str, str], float], dataset: str, method: str) -> str:
    mean = paper_value(table, dataset, method, "mean")
    if mean is not None:
        return f"{mean:.2f}"
    known = [(key[2], value) for key, value in table.items() if key[:2] == (dataset, method)]
    return "; ".join(f"{stat}: {value:.2f}" for stat, value in known) or "—"


def resplit_table(run_: Run, mode: str) -> list[list[str]]:
    """Mean ± std over re-splits (paper split included) of each split's mean PRMSE and ADE."""
    rows = [["Method", "PRMSE [m] mean ± std", "ADE [m] mean ± std", "splits"]]
    for method in run_.config.methods:
        per_split = [
            means for split in run_.splits
            if (means := _means([o for o in run_.outcomes if o.split == split.name], method,
                                mode)) is not None
        ]
        if not per_split:
            rows.append([_label(method), "—", "—", "0"])
            continue
        values = np.array(per_split)
        rows.append([_label(method), f"{values[:, 0].mean():.2f} ± {values[:, 0].std():.2f}",
                     f"{values[:, 1].mean():.2f} ± {values[:, 1].std():.2f}",
                     str(len(per_split))])
    return rows


def failures(run_: Run) -> list[str]:
    lines = [f"fitting {m} on {s}: {e}" for (s, m), e in run_.fit_errors.items()]
    lines += [f"{o.method} on {o.recording} ({o.split}): {o.error}" for o in run_.outcomes
              if not o.ok and (o.split, o.method) not in run_.fit_errors]
    return lines


def _title(run_: Run) -> str:
    names = {"dogmotion": "DogMotion (real dogs)", "grandtour": "GrandTour (legged robot)",
             "sim": "simulated dogs (demo)"}
    return f"dogdr reproduce: {names[run_.config.dataset]}"


def markdown(run_: Run) -> str:
    split = run_.splits[0]
    lines = [f"# {_title(run_)}", "",
             f"Calibration (Weinberg gain): {', '.join(split.calibration) or '—'}; training: "
             f"{', '.join(split.train)}; test: {', '.join(split.test)}.", ""]
    for mode in run_.config.alignments:
        lines += [f"## The paper's protocol, alignment `{mode}`", ""]
        lines += [*markdown_table(paper_table(run_, mode)), ""]
    if len(run_.splits) > 1:
        for mode in run_.config.alignments:
            lines += [f"## Re-splits ({len(run_.splits) - 1} random + the paper's), `{mode}`", ""]
            lines += [*markdown_table(resplit_table(run_, mode)), ""]
    problems = failures(run_)
    lines += ["## Failures", ""] + ([f"- {p}" for p in problems] or ["none"]) + [""]
    if run_.missing:
        lines += [f"Trajectories of the protocol missing from the dataset (skipped): "
                  f"{', '.join(run_.missing)}.", ""]
    lines += [
        "PRMSE: RMS horizontal position error at the ground-truth epochs; ADE: |l_GT − l_est|."
        " Alignment modes (DESIGN.md §4): `start` matches the first 10 m of path (honest);"
        " `endpoint` the start-to-end direction, as the paper's evaluation does. The paper's"
        " numbers use its own evaluation; dogdr knows only the ones listed.",
        "",
        f"Total time {run_.timing_s['total_s']:.1f} s; configuration, seeds, versions and "
        "timing in run.json.",
    ]
    return "\n".join(lines) + "\n"


def summary_figure(run_: Run) -> Figure:
    """Mean PRMSE and ADE per method on the paper's split (first alignment), metres."""
    mode = run_.config.alignments[0]
    paper = [o for o in run_.outcomes if o.split == "paper"]
    methods = [m for m in run_.config.methods if _means(paper, m, mode) is not None]
    means = np.array([_means(paper, m, mode) for m in methods]).reshape(-1, 2)
    figure = Figure(figsize=(7.0, 3.6))
    axes = figure.subplots(1, 2)
    for column, (ax, what) in enumerate(zip(axes, ("PRMSE [m]", "ADE [m]"), strict=True)):
        ax.bar([_label(m) for m in methods], means[:, column] if len(methods) else [])
        ax.set_ylabel(f"mean {what}")
        ax.set_xlabel("method")
        ax.set_yscale("log")
        ax.set_title(f"{what.split()[0]}, alignment {mode}")
        ax.tick_params(axis="x", labelrotation=20)
    figure.tight_layout()
    return figure


def write_report(run_: Run) -> None:
    out = run_.config.out
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    mode = run_.config.alignments[0]
    paths = []
    for name in run_.splits[0].test:
        chosen = [o for o in run_.outcomes if o.split == "paper" and o.recording == name and o.ok]
        estimates = [(_label(o.method), _read_track(out, o), o.metrics[mode].alignment_angle_rad)
                     for o in chosen if o.track_file]
        path = figures / f"{name}.png"
        save_figure(track_figure(run_.truths.get(name), estimates,
                                 f"{_name(run_, name)}, alignment {mode}"), path)
        paths.append(path)
    save_figure(summary_figure(run_), figures / "summary.png")
    atomic_write_text(out / "results.json",
                      json.dumps(result_rows(run_), indent=1, allow_nan=False) + "\n")
    atomic_write_text(out / "results.md", markdown(run_))
    atomic_write_text(out / "run.json", json.dumps(run_record(run_), indent=2) + "\n")
    atomic_write_text(out / "report.html", report_html(run_, [figures / "summary.png", *paths]))


def _read_track(out: Path, o: Outcome) -> Track:
    from dogdr.io.export import read_track_csv

    assert o.track_file is not None
    return read_track_csv(out / o.track_file)


def run_record(run_: Run) -> dict[str, Any]:
    from dogdr.nn.checkpoint import versions

    return {
        "config": run_.config.to_json(),
        "splits": [asdict(s) for s in run_.splits],
        "seeds": {s.name: s.seed for s in run_.splits},
        "versions": versions(),
        "timing_s": run_.timing_s,
        "failures": failures(run_),
        "missing_trajectories": run_.missing,
    }


def _html_table(rows: list[list[str]]) -> str:
    def cell(text: str, tag: str) -> str:
        bold = text.startswith("**") and text.endswith("**")
        body = html.escape(text.strip("*"))
        return f"<{tag}>{'<b>' + body + '</b>' if bold else body}</{tag}>"

    head = "".join(cell(c, "th") for c in rows[0])
    body = "".join("<tr>" + "".join(cell(c, "td") for c in row) + "</tr>" for row in rows[1:])
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def report_html(run_: Run, figures: Sequence[Path]) -> str:
    """One self-contained HTML page: tables, embedded PNG figures, the configuration."""
    parts = [f"<h1>{html.escape(_title(run_))}</h1>"]
    split = run_.splits[0]
    parts.append(f"<p>Calibration: {html.escape(', '.join(split.calibration) or '—')}; "
                 f"training: {html.escape(', '.join(split.train))}; test: "
                 f"{html.escape(', '.join(split.test))}.</p>")
    for mode in run_.config.alignments:
        parts += [f"<h2>The paper's protocol, alignment <code>{mode}</code></h2>",
                  _html_table(paper_table(run_, mode))]
    if len(run_.splits) > 1:
        for mode in run_.config.alignments:
            parts += [f"<h2>Re-splits, <code>{mode}</code></h2>",
                      _html_table(resplit_table(run_, mode))]
    problems = failures(run_)
    parts.append("<h2>Failures</h2>" + ("<ul>" + "".join(
        f"<li>{html.escape(p)}</li>" for p in problems) + "</ul>" if problems else "<p>none</p>"))
    parts.append("<h2>Figures</h2>")
    for path in figures:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        parts.append(f'<figure><img alt="{html.escape(path.stem)}" '
                     f'src="data:image/png;base64,{data}"><figcaption>'
                     f"{html.escape(path.stem)}</figcaption></figure>")
    parts.append("<h2>Configuration, seeds, versions, timing</h2><pre>"
                 + html.escape(json.dumps(run_record(run_), indent=2)) + "</pre>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #999;"
             "padding:3px 8px;text-align:right}img{max-width:100%}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
            f"{html.escape(_title(run_))}</title><style>{style}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")

"""What the Section V experiments share: the committed policies, the command-line options every
experiment takes, atomic result files and matplotlib figures.

Every experiment writes under `experiments/results/<name>/` (or `--out`): `results.json` (and CSV where a
table helps) and PNG figures, each written atomically (a temporary file renamed into place), so a run cut
short leaves the previous complete files, never half a file. Beside each policy it names, results.json
records the SHA-256 of the policy file it measured (`file_sha256`), so a folder not rerun after a policy
is replaced is told apart from one that was (targets.py).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import pathlib
import sys

from mjx_digit import cli_args, export, runlog

ROOT = pathlib.Path(__file__).resolve().parents[1]
POLICIES = ROOT / "experiments" / "policies"
RESULTS = ROOT / "experiments" / "results"
POLICY = {task: str(POLICIES / f"{task}.npz") for task in ("slope", "stair", "command")}
EXIT_BAD_INPUT = 2


file_sha256 = export.file_sha256  # SHA-256 (hex) of a file's bytes


def policy_sha256s(tasks) -> dict[str, str]:
    """{task: file_sha256 of its committed policy file POLICY[task]}."""
    return {t: file_sha256(POLICY[t]) for t in tasks}


def policy_file_sha256(policy: str) -> str | None:
    """file_sha256 of a policy given as a file; None for one given by name (hand-tuned-<task>, stand)."""
    return file_sha256(policy) if os.path.isfile(policy) else None


def parser(name: str, doc: str) -> argparse.ArgumentParser:
    """The options of every experiment: --quick (the CPU variant), --backend, --workers, --out, --seed."""
    p = argparse.ArgumentParser(prog=f"python experiments/{name}.py", description=doc.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="the CPU-sized variant (fewer points, episodes, seconds)")
    p.add_argument("--backend", default="mujoco", choices=("mjx", "mujoco", "both"),
                   help="mjx (batched), mujoco (native float64) or both side by side")
    p.add_argument("--workers", type=cli_args.positive_int, default=os.cpu_count() or 1, help="native backend: processes")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=pathlib.Path, default=None, help=f"output folder (default experiments/results/{name}[-quick])")
    return p


def out_dir(args, name: str) -> pathlib.Path:
    d = args.out if args.out is not None else RESULTS / (f"{name}-quick" if args.quick else name)
    d.mkdir(parents=True, exist_ok=True)
    return d


def backends(args) -> tuple[str, ...]:
    return ("mjx", "mujoco") if args.backend == "both" else (args.backend,)


def fail(message: str) -> None:
    """Bad input: a clear error, exit code 2, nothing written."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(EXIT_BAD_INPUT)


def _clean(obj):
    """JSON-safe: NaN and infinities become None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _clean(obj.tolist())
    return obj


def write_atomic(path, write) -> None:
    """runlog.write_atomic (temporary file, fsync, rename, directory sync), its folder made first."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    runlog.write_atomic(str(path), write)


def write_text(path, text: str) -> None:
    write_atomic(path, lambda f: f.write(text.encode()))


def write_json(path, obj) -> None:
    write_atomic(path, lambda f: f.write((json.dumps(_clean(obj), indent=1, allow_nan=False) + "\n").encode()))


def write_csv(path, rows: list[dict]) -> None:
    """Rows of dicts with the same keys as one CSV (NaN written empty)."""
    import io

    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v) for k, v in _clean(r).items()})
    write_atomic(path, lambda f: f.write(buf.getvalue().encode()))


def figure(*args, **kwargs):
    """A new matplotlib figure (Agg backend; matplotlib is the optional `figures` extra)."""
    try:
        import matplotlib
    except ImportError:
        fail("matplotlib is missing: pip install -e '.[figures]'")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig, path, tight_layout: bool = True) -> None:
    """Write `fig` as a PNG atomically and close it. tight_layout=False: the figure keeps the layout its maker
    set (a colorbar over several axes, space kept for a figure legend), cropped to its contents instead."""
    import matplotlib.pyplot as plt

    if tight_layout:
        fig.tight_layout()
    write_atomic(path, lambda f: fig.savefig(f, format="png", dpi=110, **({} if tight_layout else {"bbox_inches": "tight"})))
    plt.close(fig)


def results_folder(results_root, name: str) -> str | None:
    """For a report: `name` if <results_root>/<name>/results.json exists, else `name`-quick if that one
    does, else None."""
    root = pathlib.Path(results_root)
    return next((n for n in (name, f"{name}-quick") if (root / n / "results.json").is_file()), None)


def load_results(results_root, name: str):
    """(the results.json document, its folder name) of experiment `name` under results_root (the full run's
    folder, else the quick one: results_folder), or (None, None) when neither exists."""
    folder = results_folder(results_root, name)
    if folder is None:
        return None, None
    return json.load(open(pathlib.Path(results_root) / folder / "results.json")), folder


def summary_row(summary: dict, **extra) -> dict:
    """A flat row: the extra keys first, then the evaluation summary's."""
    return dict(extra) | dict(summary)

"""One-off backfill for the results folders measured before they recorded the SHA-256 of the policy file
they measured (the writers record it since; targets.py judges a folder fresh by it): writes the committed
policies' hashes (common.file_sha256 of common.POLICY[task]) into those folders' results.json where absent.

Git shows every folder below last rewritten in the same commit as, or after, the commit that last changed
each committed policy file it measured (command.npz a09a78c, slope.npz 1cd87f7, stair.npz c35b642;
limits/, robustness/, gate/command.json, at_target/, push_phase/ and targets/ in a09a78c; cot/ and
gate/slope.json in 1cd87f7; gate/stair.json in c35b642), so the committed files are the files they
measured. Only a policy named as a committed file (its task name, or a path ending in
experiments/policies/TASK.npz) is stamped; a hash already there that differs from the committed file's is
refused (exit 2, nothing written), never overwritten. Each file is rewritten atomically with its writer's
own JSON layout (common.write_json; gate/: runlog.write_json_atomic), the hash where its writer now puts it.

    python experiments/stamp_results.py               # experiments/results/
    python experiments/stamp_results.py --root DIR    # another results root
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import common  # noqa: E402
from mjx_digit import runlog  # noqa: E402

TASKS = tuple(common.POLICY)


def _task(policy: str) -> str | None:
    """The task whose committed policy file `policy` names (the task's name or its file's path), else None."""
    if policy in common.POLICY:
        return policy
    parts = pathlib.PurePath(policy).parts[-3:]
    return next((t for t in TASKS if parts == ("experiments", "policies", f"{t}.npz")), None)


def _put(d: dict, key: str, value, after: str | None, where: str) -> tuple[dict, list[str]]:
    """`d` with `value` (a hash, or {task: hash} merged into the one there) under `key`, placed right after
    `after` (None: at the end) where new, and the tasks (or the key) it added. ValueError where `d` holds
    another hash already."""
    old = d.get(key)
    if isinstance(value, dict):
        old = old or {}
        bad = [f"{key} of {t}" for t in value if t in old and old[t] != value[t]]
        added = [t for t in value if t not in old]
        value = old | {t: value[t] for t in added}
    else:
        bad = [key] if old is not None and old != value else []
        added = [] if old is not None else [key]
    if bad:
        raise ValueError(f"{where}: {bad[0]} holds another hash than the committed file's (measured with another "
                         f"policy file): nothing written")
    if not added:
        return d, []
    if key in d or after not in d:
        return d | {key: value}, added
    out = {}
    for k, v in d.items():
        out[k] = v
        if k == after:
            out[key] = value
    return out, added


def stamp(root: pathlib.Path) -> dict[pathlib.Path, tuple[dict, list[str]]]:
    """{results file under `root`: (its document with the committed hashes put in, what was added)} of the
    files that lacked some. ValueError (before anything is written) where one holds another hash."""
    sha = common.policy_sha256s(TASKS)
    changed = {}

    def fill(rel: str, fix) -> None:
        path = root / rel
        if not path.is_file():
            print(f"{rel}: missing, skipped")
            return
        done = []

        def put(d: dict, key: str, tasks: list, after: str | None, mapped: bool = False) -> dict:
            if not tasks:
                return d
            d, added = _put(d, key, {t: sha[t] for t in tasks} if mapped else sha[tasks[0]], after, rel)
            done.extend(f"{key} {t if mapped else tasks[0]}" for t in added)
            return d

        try:
            doc = fix(json.loads(path.read_text()), put)
        except (KeyError, TypeError, AttributeError) as e:
            raise ValueError(f"{rel}: not a results file of its experiment (no {e})") from None
        if done:
            changed[path] = (doc, done)

    def limits(doc, put):
        for pol, entry in doc["policies"].items():
            if t := _task(entry.get("file", "")):
                doc["policies"][pol] = put(entry, "sha256", [t], "file")
        return doc

    def at_target(doc, put):
        doc["entries"] = [put(e, "sha256", [t], "policy") if (t := _task(e["policy"])) else e for e in doc["entries"]]
        return doc

    def push_phase(doc, put):
        doc["results"] = {k: put(r, "sha256", [t], "policy") if (t := _task(r["policy"])) else r
                          for k, r in doc["results"].items()}
        return doc

    def targets(doc, put):
        if doc.get("measured"):
            doc["measured"] = put(doc["measured"], "policy_sha256", [t for t in TASKS if t in doc["measured"]["bands"]],
                                  None, True)
        return doc

    fill("limits/results.json", limits)
    fill("robustness/results.json", lambda d, put: put(d, "policy_sha256", [
        t for t in TASKS if any(r["policy"] == t for r in d["rows"])], None, True))
    fill("cot/results.json", lambda d, put: put(d, "policy_sha256", [
        t for t, p in d["policies"].items() if _task(p) == t], "policies", True))
    for task in TASKS:
        fill(f"gate/{task}.json", lambda d, put: put(d, "policy_sha256", [t] if (t := _task(d["policy"])) else [], "policy"))
    fill("at_target/results.json", at_target)
    fill("push_phase/results.json", push_phase)
    fill("targets/results.json", targets)
    return changed


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python experiments/stamp_results.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--root", type=pathlib.Path, default=common.RESULTS, help="the results root (default experiments/results)")
    args = p.parse_args(argv)
    try:
        changed = stamp(args.root)  # every file checked before any is written
    except ValueError as e:  # also a file that is no JSON
        common.fail(str(e))
    for path, (doc, done) in changed.items():
        if path.parent.name == "gate":
            runlog.write_json_atomic(str(path), doc)  # mjx_digit.gate's layout
        else:
            common.write_json(path, doc)
        print(f"{path.relative_to(args.root)}: {', '.join(done)}")
    print(f"stamped {len(changed)} file(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

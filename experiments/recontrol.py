"""Carry an exported policy over to a changed controller constant of its task (export.recontrol): the
matrix, normaliser and action offset stay; the controller fields become this code's (config.TASK_CONTROL),
and the file's config JSON records what changed, from what, and why.

    python experiments/recontrol.py experiments/policies/stair.npz --reason "swing height 0.14 -> 0.22 m ..."

Writes in place (atomically) unless --out is given; prints the changed fields as JSON. A policy so carried
over was not trained under the new constant: measure it again (limits, targets, gate) before relying on it.
"""

from __future__ import annotations

import argparse
import json
import sys

import common  # noqa: F401,E402  (experiments/ is the script's folder)

from mjx_digit import config, export  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("policy", help="exported .npz")
    ap.add_argument("--reason", required=True, help="why the controller changed (recorded in the file)")
    ap.add_argument("--out", help="where to write (default: in place)")
    args = ap.parse_args(argv)
    try:
        pol = export.load_policy(args.policy, expected_model_sha256=export.model_sha256())
        changed = export.recontrol(args.policy, args.out or args.policy, config.control_config(pol.task), args.reason)
    except (export.PolicyFileError, OSError, ValueError) as error:
        print(f"recontrol: {error}", file=sys.stderr)
        return 2
    print(json.dumps(changed))
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env bash
set -x
cd /work/main
while ! grep -q ADOPT_DONE runs/s40/adopt.log; do sleep 10; done
PY=.venv/bin/python
date -u
$PY experiments/pushes.py phase --workers 2
date -u
$PY experiments/targets.py --table-only
$PY experiments/report.py
date -u
echo ADOPT2_DONE

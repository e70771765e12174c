#!/bin/bash
# one quickstart alone, then two side by side, all with the default thread setting
SCENE="$(cd "$(dirname "$0")/.." && pwd)/inputs/quickstart.toml"
# usage: VENV=.venv OUT=folder bash benchmarks/quickstart_pair.sh  (about 16 min on 2 cores; time nothing beside it)
source ${VENV:-.venv}/bin/activate
mkdir -p "${OUT:-quickstart_pair}" && cd "${OUT:-quickstart_pair}"
T='%e s wall, %U s user, %S s sys, %c involuntary switches'
/usr/bin/time -f "alone: $T" -o alone.time dpdbridge run "$SCENE" -o alone.h5 --force 2> alone.log
/usr/bin/time -f "pair A: $T" -o pairA.time dpdbridge run "$SCENE" -o pairA.h5 --force 2> pairA.log &
/usr/bin/time -f "pair B: $T" -o pairB.time dpdbridge run "$SCENE" -o pairB.h5 --force 2> pairB.log &
wait
cat alone.time pairA.time pairB.time
python - <<'PY'
import numpy as np
from dpdbridge import output
last = []
for p in ("alone.h5", "pairA.h5", "pairB.h5"):
    with output.open_run(p) as h5:
        last.append(output.read_last_frame(h5)[:6])
same = [all(np.array_equal(x, y) for x, y in zip(last[0], s)) for s in last[1:]]
print(f"last frame (step {last[0][0]}) of each pair member equals the lone run's, bit for bit: {same}")
PY

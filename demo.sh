#!/usr/bin/env bash
# The main job on a built-in example: generate a five-limbed creature, decompose it in a
# real headless Blender, write out/creature.blend, out/creature.png and out/creature.json,
# and print the parts found. Sets itself up on a fresh Debian machine (scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh >&2
mkdir -p out
.venv/bin/python - <<'PY'
import numpy as np
from bench.creatures import make_creature
c = make_creature(n_limbs=5, seed=0)
with open("out/creature.off", "w") as fh:
    fh.write(f"OFF\n{len(c.vertices)} {len(c.faces)} 0\n")
    np.savetxt(fh, c.vertices, fmt="%.6f")
    np.savetxt(fh, np.c_[np.full(len(c.faces), 3), c.faces], fmt="%d")
print(f"generated out/creature.off: {len(c.faces)} faces, {c.n_parts} limbs")
PY
blender -b --factory-startup --python-exit-code 1 -P pcaseg_addon/batch.py -- \
    --input out/creature.off --output out/creature.blend --preview out/creature.png \
    --json out/creature.json --seg out/creature.seg 2>&1 | grep -v -e "^EGL" -e "EGL rendering" -e "^$"
.venv/bin/python - <<'PY'
import json
report = json.load(open("out/creature.json"))
for obj in report.get("objects", [report]):
    print(f"{obj.get('name', 'creature')}: {len(obj['parts']) - 1} parts")
    for part in obj["parts"]:
        print(f"  {part['name']:8s} {part['n_faces']:6d} faces  {100 * part['area_fraction']:5.1f}% of the area")
PY
echo "wrote out/creature.blend, out/creature.png, out/creature.json, out/creature.seg"

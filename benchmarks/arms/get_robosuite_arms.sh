#!/usr/bin/env bash
# The public arm models the "bring your own arm" benchmark runs: the UR5e (Universal
# Robots, 6-DOF) and the LBR iiwa 14 (KUKA, 7-DOF), as the robosuite package ships them
# (MJCF with torque motors, collision meshes). Downloads robosuite's wheel from PyPI once
# (157 MB, no install: nothing of robosuite is imported) and unpacks the two arms here, into
# robosuite/ (ignored by git). Then:
#   autograsp bench pick --robot benchmarks/arms/ur5e.yaml
#   autograsp bench pick --robot benchmarks/arms/iiwa.yaml
set -euo pipefail
PY=${PY:-python3}
case $PY in */*) PY="$(cd "$(dirname "$PY")" && pwd)/$(basename "$PY")" ;; esac  # before the cd below
cd "$(dirname "$0")"
VERSION=1.5.2
if [ ! -f robosuite/ur5e/robot.xml ] || [ ! -f robosuite/iiwa/robot.xml ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  "$PY" -m pip download -q --no-deps "robosuite==$VERSION" -d "$tmp"
  "$PY" - "$tmp"/robosuite-"$VERSION"-*.whl <<'PYEOF'
import sys, zipfile, pathlib
out = pathlib.Path("robosuite")
with zipfile.ZipFile(sys.argv[1]) as z:
    for name in z.namelist():
        for arm in ("ur5e", "iiwa"):
            prefix = f"robosuite/models/assets/robots/{arm}/"
            if name.startswith(prefix) and not name.endswith("/"):
                dest = out / arm / name[len(prefix):]
                dest.parent.mkdir(parents=True, exist_ok=True)
                dest.write_bytes(z.read(name))
PYEOF
fi
echo "arms in $(pwd)/robosuite: $(ls robosuite | tr '\n' ' ')"

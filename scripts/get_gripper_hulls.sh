#!/usr/bin/env bash
# Regenerate assets/meshes/{finger,hand}_hull.obj from robosuite 1.5.1's collision meshes.
#
# Downloads the pinned robosuite wheel from PyPI with pip (no install), checks its sha256,
# extracts grippers/meshes/panda_gripper/{finger,hand}.stl and the licence with Python's stdlib
# `zipfile`, and writes each mesh's convex hull (what MuJoCo collides; 18 and 102 vertices)
# with the `convex_hull` example of vtlift-sim. The result must equal the committed files:
#   bash scripts/get_gripper_hulls.sh && git diff --exit-code assets/meshes
set -euo pipefail

RS_VERSION=1.5.1
WHEEL_SHA256=39810a9e9f193455fcb13a9b4846424abef77481ac3091892c2077c88dcdc153
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

python3 -m pip download --quiet --no-deps --dest "$work" "robosuite==$RS_VERSION" >&2
wheel="$(ls "$work"/robosuite-"$RS_VERSION"-*.whl)"
sha="$(sha256sum "$wheel" | cut -d' ' -f1)"
echo "get_gripper_hulls: $(basename "$wheel") sha256 $sha" >&2
if [[ -n "$WHEEL_SHA256" && "$sha" != "$WHEEL_SHA256" ]]; then
  echo "get_gripper_hulls: ERROR: expected sha256 $WHEEL_SHA256" >&2
  exit 1
fi
python3 - "$wheel" "$work" <<'PY'
import sys, zipfile
wheel, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z:
    for name in ["finger.stl", "hand.stl"]:
        data = z.read("robosuite/models/assets/grippers/meshes/panda_gripper/" + name)
        open(f"{out}/{name}", "wb").write(data)
    lic = [n for n in z.namelist() if n.endswith(".dist-info/LICENSE")][0]
    open(f"{out}/LICENSE", "wb").write(z.read(lic))
PY
mkdir -p "$repo_root/assets/meshes"
for m in finger hand; do
  (cd "$repo_root" && cargo run --quiet --release -p vtlift-sim --example convex_hull -- \
    "$work/$m.stl" "assets/meshes/${m}_hull.obj" \
    "Convex hull of robosuite $RS_VERSION models/assets/grippers/meshes/panda_gripper/$m.stl" \
    "(MIT licence, see assets/meshes/NOTICE.md); regenerate: bash scripts/get_gripper_hulls.sh" \
    "frame: the robosuite body the mesh is attached to, metres")
done
cp "$work/LICENSE" "$repo_root/assets/meshes/LICENSE.robosuite"

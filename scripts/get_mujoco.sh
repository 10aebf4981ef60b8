#!/usr/bin/env bash
# Fetch the MuJoCo 3.3.7 shared library + headers for the optional `mujoco` cargo feature.
#
# Downloads the pinned PyPI wheel `mujoco==3.3.7` (cp311, manylinux_2_28, x86_64) with pip,
# checks its sha256, and unpacks only the library, the headers and the licences with Python's
# stdlib `zipfile` into ${MUJOCO_HOME:-<repo>/.mujoco} (git-ignored). No Python package is
# installed. Idempotent: a second run does nothing but print the environment.
#
# Usage:  eval "$(bash scripts/get_mujoco.sh)"   then   cargo test --features mujoco
# (sim/build.rs also finds <repo>/.mujoco/mujoco by itself, so the eval is optional when
# MUJOCO_HOME is left at its default.)
#
# Logs go to stderr; stdout carries only `export MUJOCO_DIR='...'` lines. Under `set -e` do not
# write `eval "$(bash scripts/get_mujoco.sh)"` directly, since `eval ""` succeeds when the
# download fails; capture first:  mj_env="$(bash scripts/get_mujoco.sh)"; eval "$mj_env"
set -euo pipefail

MJ_VERSION=3.3.7
WHEEL_SHA256=9371506f0df2d82152685fc8d38465843abcea8d371745ea7c125001e8f3f2d8
WHEEL_PLATFORM=manylinux_2_28_x86_64
WHEEL_PYTHON=3.11

log() { echo "get_mujoco: $*" >&2; }
die() { log "ERROR: $*"; exit 1; }

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="${MUJOCO_HOME:-$repo_root/.mujoco}"
libdir="$dest/mujoco"
lib="$libdir/libmujoco.so.$MJ_VERSION"

emit_env() {
  printf "export MUJOCO_DIR='%s'\n" "$libdir"
  printf "export MUJOCO_DYNAMIC_LINK_DIR='%s'\n" "$libdir"
}

if [[ -f "$lib" && -f "$libdir/include/mujoco/mujoco.h" ]]; then
  log "MuJoCo $MJ_VERSION already present in $libdir"
  emit_env
  exit 0
fi

case "$(uname -s)-$(uname -m)" in
  Linux-x86_64) ;;
  *) die "only Linux x86_64 is pinned (wheel $WHEEL_PLATFORM); got $(uname -s)-$(uname -m)" ;;
esac

command -v python3 >/dev/null 2>&1 || die "python3 not found (Debian: apt-get install python3-pip)"
python3 -m pip --version >/dev/null 2>&1 || die "pip not found for python3 (Debian: apt-get install python3-pip)"

mkdir -p "$dest/wheel"
log "downloading mujoco==$MJ_VERSION ($WHEEL_PLATFORM, cp${WHEEL_PYTHON/./}) into $dest/wheel"
python3 -m pip download --quiet --no-deps --only-binary=:all: \
  --platform "$WHEEL_PLATFORM" --python-version "$WHEEL_PYTHON" --implementation cp \
  -d "$dest/wheel" "mujoco==$MJ_VERSION" >&2 \
  || die "pip download of mujoco==$MJ_VERSION failed"

shopt -s nullglob
wheels=("$dest/wheel"/mujoco-"$MJ_VERSION"-cp311-cp311-*x86_64*.whl)
shopt -u nullglob
[[ ${#wheels[@]} -eq 1 ]] || die "expected exactly one mujoco-$MJ_VERSION cp311 x86_64 wheel in $dest/wheel, found ${#wheels[@]}"
whl="${wheels[0]}"

if ! echo "$WHEEL_SHA256  $whl" | sha256sum -c --quiet - >&2; then
  rm -f "$whl"
  die "sha256 mismatch for $(basename "$whl") (expected $WHEEL_SHA256); file removed"
fi
log "sha256 ok: $(basename "$whl")"

# Extract into a staging folder, then move into place, so an interrupted run never leaves a
# half-populated $libdir that the idempotency check above would accept.
stage="$dest/.stage.$$"
rm -rf "$stage"
trap 'rm -rf "$stage"' EXIT
python3 - "$whl" "$stage" "$MJ_VERSION" <<'PY' >&2
import sys, zipfile, os, stat
whl, stage, ver = sys.argv[1], sys.argv[2], sys.argv[3]
keep = ("mujoco/libmujoco.so", "mujoco/include/", f"mujoco-{ver}.dist-info/licenses/")
n = 0
with zipfile.ZipFile(whl) as z:
    for info in z.infolist():
        name = info.filename
        if not name.startswith(keep) or name.endswith("/"):
            continue
        # zipfile.extract sanitises '..' and absolute paths.
        path = z.extract(info, stage)
        mode = (info.external_attr >> 16) & 0o777
        if mode:
            os.chmod(path, mode)
        n += 1
print(f"get_mujoco: extracted {n} files", file=sys.stderr)
PY

[[ -f "$stage/mujoco/libmujoco.so.$MJ_VERSION" ]] || die "wheel did not contain mujoco/libmujoco.so.$MJ_VERSION"
[[ -f "$stage/mujoco/include/mujoco/mujoco.h" ]] || die "wheel did not contain mujoco/include/mujoco/mujoco.h"

rm -rf "$libdir" "$dest/licenses"
mv "$stage/mujoco" "$libdir"
if [[ -d "$stage/mujoco-$MJ_VERSION.dist-info/licenses" ]]; then
  mv "$stage/mujoco-$MJ_VERSION.dist-info/licenses" "$dest/licenses"
fi
# Only needed by tools that want an unversioned name (mujoco-rs, pkg-config); the cargo build
# links the versioned soname directly.
ln -sf "libmujoco.so.$MJ_VERSION" "$libdir/libmujoco.so"

log "MuJoCo $MJ_VERSION installed in $libdir (licences in $dest/licenses)"
emit_env

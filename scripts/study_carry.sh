#!/usr/bin/env bash
# Carries an unfinished `vtlift reproduce` run from one machine to the next through git.
#
#   scripts/study_carry.sh save    RUN_DIR [--partial]   # RUN_DIR → carry/<name of RUN_DIR>/
#   scripts/study_carry.sh restore RUN_DIR               # carry/<name>/ → RUN_DIR (no overwrite)
#
# `carry/` is the repository's (committed, so the next session's checkout has it);
# VTLIFT_CARRY_DIR names another folder (CI uses one under target/).
#
# What is carried: `stages.json` and every finished model directory (`models/<name>/`);
# with --partial also `models/.partial/` (an IQL run's checkpoints, ~13 MB: it resumes
# where it stopped). What is not: the recordings (`data/`, ~1.3 GB for the study), which
# the collect stage records again, byte for byte, in about a minute; evaluation records and
# later stages, which are rebuilt. The pipeline reuses a carried model only when the stage
# log says it finished, its files hash as logged and the stage's inputs (the recordings)
# hash as they did: a model that the current code would not reproduce is trained again.
set -euo pipefail

usage() {
  echo "usage: $0 save RUN_DIR [--partial] | restore RUN_DIR" >&2
  exit 2
}

[ $# -ge 2 ] || usage
cmd=$1
run=${2%/}
partial=no
[ "${3:-}" = "--partial" ] && partial=yes
repo=$(cd "$(dirname "$0")/.." && pwd)
carry="${VTLIFT_CARRY_DIR:-$repo/carry}/$(basename "$run")"

case "$cmd" in
  save)
    [ -f "$run/stages.json" ] || { echo "error: $run/stages.json not found: not a run folder" >&2; exit 1; }
    tmp="$carry.tmp"
    rm -rf "$tmp"
    mkdir -p "$tmp/models"
    cp "$run/stages.json" "$tmp/"
    n=0
    for d in "$run"/models/*/; do
      [ -d "$d" ] || continue
      cp -r "${d%/}" "$tmp/models/"
      n=$((n + 1))
    done
    if [ "$partial" = yes ] && [ -d "$run/models/.partial" ]; then
      cp -r "$run/models/.partial" "$tmp/models/"
    fi
    {
      echo "# Carried state of an unfinished run"
      echo
      echo "Saved $(date -u +%FT%TZ) from \`$run\` with the checkout at $(git -C "$repo" rev-parse --short HEAD) (the binaries of each"
      echo "sitting are named in \`stages.json\`)"
      echo "on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs) ($(nproc) cores)."
      echo "$n model directories$( [ "$partial" = yes ] && [ -d "$run/models/.partial" ] && echo ' and the IQL checkpoints of the unit in progress')."
      echo
      echo "Resume on any machine: \`scripts/study_carry.sh restore DIR\` into a fresh folder named"
      echo "\`$(basename "$run")\` (\`runs/$(basename "$run")\`, say), then the same \`vtlift reproduce\` command"
      echo "with \`--out DIR\`; \`scripts/study_carry.sh\` says what is reused and when."
    } > "$tmp/README.md"
    rm -rf "$carry"
    mv "$tmp" "$carry"
    echo "saved $n model directories and stages.json to $carry ($(du -sh "$carry" | cut -f1))"
    ;;
  restore)
    [ -d "$carry" ] || { echo "error: nothing carried for $(basename "$run") ($carry)" >&2; exit 1; }
    mkdir -p "$run/models"
    if [ ! -e "$run/stages.json" ]; then
      cp "$carry/stages.json" "$run/"
    elif ! cmp -s "$carry/stages.json" "$run/stages.json"; then
      echo "warning: $run/stages.json exists and differs from the carried one: kept it; models the" >&2
      echo "  run's own log does not list will be trained again (restore into a fresh folder)" >&2
    fi
    cp -r -n "$carry/models/." "$run/models/"
    echo "restored $carry into $run"
    ;;
  *) usage ;;
esac

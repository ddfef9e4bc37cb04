#!/usr/bin/env bash
# Sweep every COLMAP workspace under a folder (one sweep folder per workspace and mode),
# then pool the tables with scripts/pool_results.sh (colmap-holdout stats and plot).
#
# Usage: scripts/sweep_all.sh ROOT OUTDIR [MODE] [-- extra `colmap-holdout sweep` options]
#
#   ROOT    folder holding workspaces (ROOT/NAME/database.db; ROOT itself may be one)
#   OUTDIR  where the sweeps go: OUTDIR/NAME/MODE/{sweep.csv,sweep.json,levels/}
#   MODE    sparsity (default), corruption, fraction, tau, seeds or variants
#
# variants rebuilds each capture from its images, so a capture there is any ROOT/NAME
# with an images/ folder (a database.db is optional: its cameras are used if present).
# A capture holding a ground-truth COLMAP model in NAME/ground_truth/colmap_text or
# NAME/reference gets --reference to it (true_mAA).
#
# Each workspace's table is labelled with its folder name (--capture NAME), so that
# scripts/pool_results.sh can pool the tables. A rerun resumes: finished levels are
# skipped. A workspace whose sweep fails is reported and the others still run; the exit
# code is then 1. Set COLMAP_HOLDOUT to use another executable.
#
# Examples:
#   scripts/sweep_all.sh captures/ sweeps/
#   scripts/sweep_all.sh captures/ sweeps/ corruption -- --workers 2 --levels 0,0.5,0.8
#   scripts/sweep_all.sh ../shared/data sweeps/ variants -- --variants grid.toml
set -euo pipefail

usage() {
  sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//' >&2
  exit 2
}

[ "$#" -ge 2 ] || usage
case "$1" in -h|--help) usage ;; esac
root=$1
outdir=$2
shift 2
mode=sparsity
if [ "$#" -gt 0 ] && [ "$1" != "--" ]; then
  mode=$1
  shift
fi
if [ "$#" -gt 0 ] && [ "$1" = "--" ]; then
  shift
fi
case "$mode" in
  sparsity|corruption|fraction|tau|seeds|variants) ;;
  *) echo "sweep_all.sh: error: unknown mode '$mode'" >&2; usage ;;
esac
[ -d "$root" ] || { echo "sweep_all.sh: error: not a folder: $root" >&2; exit 2; }
tool=${COLMAP_HOLDOUT:-colmap-holdout}
command -v "$tool" > /dev/null || { echo "sweep_all.sh: error: '$tool' not found (activate the venv)" >&2; exit 2; }
mkdir -p "$outdir"
outdir_abs=$(cd "$outdir" && pwd)

workspaces=()
while IFS= read -r -d '' database; do
  workspace=$(cd "$(dirname "$database")" && pwd)
  case "$workspace/" in "$outdir_abs"/*) continue ;; esac  # never sweep our own outputs
  workspaces+=("$workspace")
done < <(find "$root" -mindepth 1 -maxdepth 2 -name database.db -not -path '*/.*' -print0 | sort -z)
if [ "$mode" = variants ]; then  # a capture with images and no database is swept too
  while IFS= read -r -d '' images; do
    workspace=$(cd "$(dirname "$images")" && pwd)
    case "$workspace/" in "$outdir_abs"/*) continue ;; esac
    known=0
    for seen in ${workspaces[@]+"${workspaces[@]}"}; do [ "$seen" = "$workspace" ] && known=1; done
    [ "$known" -eq 1 ] || workspaces+=("$workspace")
  done < <(find "$root" -mindepth 1 -maxdepth 2 -type d -name images -not -path '*/.*' -print0 | sort -z)
fi
[ "${#workspaces[@]}" -gt 0 ] || { echo "sweep_all.sh: error: no workspace (*/database.db) under $root" >&2; exit 2; }

failed=0
for workspace in "${workspaces[@]}"; do
  name=$(basename "$workspace")
  echo "== $name ($mode)"
  mkdir -p "$outdir/$name"
  reference=()
  if [ "$mode" = variants ]; then
    for candidate in "$workspace/ground_truth/colmap_text" "$workspace/reference"; do
      if [ -d "$candidate" ]; then reference=(--reference "$candidate"); break; fi
    done
  fi
  if ! "$tool" sweep "$workspace" --mode "$mode" --capture "$name" -o "$outdir/$name/$mode" ${reference[@]+"${reference[@]}"} "$@"; then
    echo "sweep_all.sh: $name: the sweep did not finish cleanly (see above)" >&2
    failed=$((failed + 1))
  fi
done
echo "swept ${#workspaces[@]} workspace(s) into $outdir ($failed failed)"
if [ "$failed" -lt "${#workspaces[@]}" ]; then
  "$(dirname "$0")/pool_results.sh" "$outdir" "$mode"
fi
[ "$failed" -eq 0 ]

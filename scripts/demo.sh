#!/usr/bin/env bash
# The main job on a demo archive, from a fresh Debian 12 machine: installs the packages, builds,
# writes the procedural demo motions as BVH files, imports them with labels from their names and
# lists the archive. Everything goes into ./demo/ (removed first).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh" "$root/build" -DCMAKE_BUILD_TYPE=Release
mocapdb="$root/build/cli/mocapdb"
demo="$root/demo"
rm -rf "$demo"
mkdir -p "$demo"
"$mocapdb" demo-data "$demo/bvh"
"$mocapdb" import "$demo/demo.db" "$demo/bvh" --labels '{dataset}_{content}_{style}_{take}'
"$mocapdb" list "$demo/demo.db" --where "content = 'walk'"
"$mocapdb" list "$demo/demo.db" --json -o "$demo/motions.json"
echo "demo: archive $demo/demo.db, listing in $demo/motions.json"

#!/usr/bin/env bash
# The main job on a demo archive, from a fresh Debian 12 machine: installs the packages, builds,
# writes the procedural demo motions as BVH files, imports them with labels from their names (each
# motion's prepared sequences and the coarse index are stored with it), lists the archive and runs
# similarity queries: a stored motion's 5 nearest neighbours as JSON, and a filtered one as a
# table, and the same kind of question in SQL (`mocapdb sql` with similar()), and renders a partial
# match's key poses and matrix (`mocapdb render`). Everything goes into ./demo/ (removed first).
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
"$mocapdb" config "$demo/demo.db"
"$mocapdb" query "$demo/demo.db" --id 1 -k 5 --json -o "$demo/query.json"
"$mocapdb" query "$demo/demo.db" "$demo/bvh/demo_walk_normal_001.bvh" -k 5 --where "style != 'normal'"
"$mocapdb" query "$demo/demo.db" "$demo/bvh/demo_wave_big_001.bvh" --frames 20:49 --partial --measure dtw -k 3
"$mocapdb" sql "$demo/demo.db" "SELECT s.rank, m.name, label(m.id, 'style') AS style, round(s.score, 4) AS score FROM similar('demo_walk_normal_001', 'altk', 5) AS s JOIN motions m ON m.id = s.motion_id ORDER BY s.rank"
"$mocapdb" render "$demo/demo.db" --query demo_wave_big_001 --frames 20:49 --partial --measure dtw -o "$demo/match.png"
echo "demo: archive $demo/demo.db, listing in $demo/motions.json, query results in $demo/query.json, a rendered match in $demo/match.png; browse it: $mocapdb serve $demo/demo.db"

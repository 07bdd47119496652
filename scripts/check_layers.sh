#!/usr/bin/env bash
# Fails when a folder includes a folder above it (DESIGN.md: cli -> sql -> search -> storage and
# engine -> importers -> model; engine and storage use only the model). Run by scripts/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
declare -A allowed=(
  [model]="model"
  [importers]="model importers"
  [engine]="model engine"
  [storage]="model storage"
  [search]="model importers engine storage search"
  [sql]="model importers engine storage search sql"
  [python]="model importers engine storage search sql python"
)
status=0
for folder in "${!allowed[@]}"; do
  while IFS=: read -r file include; do
    target="${include#*\"}"
    target="${target%%/*}"
    if [[ " ${allowed[$folder]} " != *" $target "* ]]; then
      echo "check_layers: $file includes $target/ (a $folder/ file may include: ${allowed[$folder]})" >&2
      status=1
    fi
  done < <(grep -rHoE '#include "[a-z_]+/' "$folder" --include='*.h' --include='*.cc' || true)
done
[ "$status" -eq 0 ] && echo "check_layers: every include runs downwards"
exit "$status"

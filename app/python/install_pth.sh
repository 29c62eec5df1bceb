#!/usr/bin/env bash
# Makes `import regiontrack` work for every python3 a new shell finds (PATH, e.g. pyenv's) and
# for /usr/bin/python3: writes regiontrack.pth into each interpreter's site-packages, pointing at
# BUILD/python (the module as built; a rebuild needs no reinstall). An interpreter without numpy
# (pyenv's) also gets BUILD/python-deps, holding only a link to Debian's numpy. Interpreters of
# another Python minor version than the module's are skipped with a note.
#   app/python/install_pth.sh [BUILD_DIR]      (tools/setup.sh runs it)
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
module_dir="$build/python"
so=$(ls "$module_dir"/regiontrack/_regiontrack.cpython-*.so 2>/dev/null | head -n 1 || true)
if [ -z "$so" ]; then
  echo "install_pth: no Python module in $module_dir (pybind11-dev missing?), skipped"
  exit 0
fi
tag=$(basename "$so" | sed -E 's/^_regiontrack\.cpython-([0-9]+)-.*/\1/')  # e.g. 311
deps="$build/python-deps"
candidates=(/usr/bin/python3)
while IFS= read -r p; do candidates+=("$p"); done < <(type -ap python3 || true)
declare -A done_sites=()
for py in "${candidates[@]}"; do
  [ -x "$py" ] || continue
  info=$("$py" -c 'import site, sys; print("%d%d" % sys.version_info[:2]); print(site.getsitepackages()[0])' 2>/dev/null) || continue
  version=$(sed -n 1p <<<"$info")
  site=$(sed -n 2p <<<"$info")
  [ -n "${done_sites[$site]:-}" ] && continue
  done_sites[$site]=1
  if [ "$version" != "$tag" ]; then
    echo "install_pth: $py is Python $version, the module is for $tag: skipped"
    continue
  fi
  lines="$module_dir"
  if ! "$py" -c 'import numpy' >/dev/null 2>&1; then
    mkdir -p "$deps"
    ln -sfn /usr/lib/python3/dist-packages/numpy "$deps/numpy"
    lines="$lines"$'\n'"$deps"
  fi
  mkdir -p "$site"
  printf '%s\n' "$lines" > "$site/regiontrack.pth"
  echo "install_pth: $py imports regiontrack from $module_dir ($site/regiontrack.pth)"
done

#!/usr/bin/env bash
# Builds the documentation site (mkdocs.yml, pages under docs/) into BUILD_DIR/docs-site with
# `mkdocs build --strict`, then checks:
# - every internal link, anchor and image of the built site, and those of README.md
#   (tools/docs_check_links.py: mkdocs itself does not check anchors);
# - that the command-line page still matches the binary's help (tools/docs_cli.py --check, when
#   BUILD_DIR has the binary);
# - that every test the Reliability page names exists (tools/docs_check_tests.py, when BUILD_DIR
#   has tests).
# Writes nothing outside BUILD_DIR. Exit status non-zero on any warning, broken link or anchor,
# stale generated page or unknown test. Needs Debian's mkdocs and mkdocs-material.
#   tools/docs.sh [BUILD_DIR]          (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$root/$build ;; esac
site=$build/docs-site

command -v mkdocs >/dev/null 2>&1 || {
  echo "docs.sh: mkdocs not found (Debian: apt-get install mkdocs mkdocs-material)" >&2
  exit 1
}
mkdir -p "$build"
cd "$root"
mkdocs build --strict --clean --config-file mkdocs.yml --site-dir "$site"
python3 tools/docs_check_links.py "$site" --markdown README.md --docs-dir docs
if [ -x "$build/app/regiontrack" ]; then
  python3 tools/docs_cli.py --binary "$build/app/regiontrack" --check docs/reference/cli.md
else
  echo "docs.sh: $build/app/regiontrack not built: the command-line page was not compared with it"
fi
if [ -f "$build/CTestTestfile.cmake" ]; then
  python3 tools/docs_check_tests.py "$build"  # every test the Reliability page names exists
else
  echo "docs.sh: $build has no tests: the Reliability page's test names were not checked"
fi
echo "docs.sh: site in $site"

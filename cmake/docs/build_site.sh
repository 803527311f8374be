#!/usr/bin/env bash
# Builds the documentation site and checks it (the test docs.site):
#   build_site.sh SOURCE_DIR BUILD_DIR
# into BUILD_DIR/docs-site: a copy of docs/ with the generated Python API page and Doxygen's C++
# reference added (the committed docs/ stays source only), then `mkdocs build --strict` and a check
# of every relative link of README.md and of the pages. Any warning fails it.
set -euo pipefail
src=$(realpath "$1")
build=$(realpath "$2")
out=$build/docs-site
fail() { echo "FAIL: $*"; exit 1; }
for tool in mkdocs doxygen; do
  command -v $tool > /dev/null || fail "$tool is not installed (scripts/setup.sh installs it)"
done

rm -rf "$out"
mkdir -p "$out"
cp -r "$src/docs" "$out/docs"
cp "$src/mkdocs.yml" "$out/mkdocs.yml"

# the Python API from the built package's docstrings (build/python)
PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}" /usr/bin/python3 "$src/cmake/docs/python_api.py" \
  "$out/docs/api/python.md" || fail "the Python API page"

# the C++ reference into the copy, so that mkdocs carries it into site/api/cpp/
(cd "$src" && { cat cmake/docs/Doxyfile; echo "OUTPUT_DIRECTORY = $out/docs/api"; } | doxygen -) \
  > "$out/doxygen.log" 2>&1 || fail "doxygen: $(cat "$out/doxygen.log")"
[ -s "$out/docs/api/cpp/index.html" ] || fail "doxygen wrote no api/cpp/index.html"

# strict: a link to a missing page or a nav entry without its file is an error; a page left out
# of the nav is only mkdocs' INFO, so that is caught here
# (its log without the terminal colours it writes even into a file)
rc=0
mkdocs build --strict --config-file "$out/mkdocs.yml" > "$out/mkdocs.raw" 2>&1 || rc=$?
sed 's/\x1b\[[0-9;]*m//g' "$out/mkdocs.raw" > "$out/mkdocs.log"
[ $rc -eq 0 ] || fail "mkdocs: $(cat "$out/mkdocs.log")"
if grep -q 'not included in the "nav"' "$out/mkdocs.log"; then
  fail "pages missing from mkdocs.yml's nav: $(grep -A20 'not included in the "nav"' "$out/mkdocs.log" | grep '^ *- ')"
fi
[ -s "$out/site/index.html" ] && [ -s "$out/site/api/cpp/index.html" ] && [ -s "$out/site/api/python.html" ] ||
  fail "the site lacks its index, the C++ or the Python API"

# links mkdocs does not check: README.md's (in the source tree), anchors, and files outside the site
readme_lines=$(wc -l < "$src/README.md")
[ "$readme_lines" -le 150 ] || fail "README.md has $readme_lines lines, more than 150"
mapfile -t pages < <(cd "$out/docs" && find . -name '*.md' -not -path './api/cpp/*' | sort)
(cd "$src" && /usr/bin/python3 cmake/docs/check_links.py README.md) || fail "README.md's links"
(cd "$out/docs" && /usr/bin/python3 "$src/cmake/docs/check_links.py" --inside . "${pages[@]}") || fail "the pages' links"
echo "ok: site in $out/site (${#pages[@]} pages, README.md $readme_lines lines)"

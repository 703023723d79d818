#!/usr/bin/env bash
# common/util/build_commit.cmake, the build-time commit stamp, on a scratch git repository: it names HEAD,
# follows a new commit without a cmake re-run, marks uncommitted changes "-dirty", leaves the file untouched
# when nothing changed (so an unchanged commit relinks nothing), and says "unknown" outside a checkout.
# Then the binary under test reports the commit of the tree it was built from.
set -euo pipefail
script="$1" prism="$2" src="$3"
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
stamp() { cmake -DSOURCE_DIR="$1" -DOUT="$d/out.cc" -P "$script"; grep -o 'return "[^"]*"' "$d/out.cc" | cut -d'"' -f2; }
git init -q "$d/repo"
git -C "$d/repo" -c user.name=t -c user.email=t@t commit -q --allow-empty -m one
echo a > "$d/repo/f" && git -C "$d/repo" add f && git -C "$d/repo" -c user.name=t -c user.email=t@t commit -q -m two
[ "$(stamp "$d/repo")" = "$(git -C "$d/repo" rev-parse --short=12 HEAD)" ] || { echo "stamp is not HEAD"; exit 1; }
touch -d '2000-01-01' "$d/out.cc"; before=$(stat -c %Y "$d/out.cc")
stamp "$d/repo" > /dev/null
[ "$(stat -c %Y "$d/out.cc")" = "$before" ] || { echo "an unchanged commit rewrote the file"; exit 1; }
echo b > "$d/repo/f"
[ "$(stamp "$d/repo")" = "$(git -C "$d/repo" rev-parse --short=12 HEAD)-dirty" ] || { echo "uncommitted change not marked"; exit 1; }
git -C "$d/repo" -c user.name=t -c user.email=t@t commit -q -am three
[ "$(stamp "$d/repo")" = "$(git -C "$d/repo" rev-parse --short=12 HEAD)" ] || { echo "stamp did not follow the new commit"; exit 1; }
mkdir "$d/plain"
[ "$(stamp "$d/plain")" = "unknown" ] || { echo "outside a checkout: not 'unknown'"; exit 1; }
# The binary: built from this tree, it names this tree's HEAD (with -dirty when the tree has changes).
if head=$(git -C "$src" rev-parse --short=12 HEAD 2>/dev/null); then
  grep -q "($head\(-dirty\)\?)" <<< "$("$prism" --version)" || { echo "prism --version: $("$prism" --version), HEAD is $head"; exit 1; }
fi
echo ok

#!/bin/sh
# Every C++ file of the project follows its .clang-format (Debian's clang-format-14, which
# scripts/setup.sh installs): format_check.sh SOURCE_DIR. To format a file: clang-format -i FILE.
set -u
cd "$1" || exit 1
format=$(command -v clang-format-14 || command -v clang-format) || {
  echo "no clang-format: scripts/setup.sh installs clang-format-14"
  exit 1
}
files=$(find common control perception sim apps tests bench fuzz -name '*.cc' -o -name '*.h' | sort)
[ -n "$files" ] || { echo "no C++ files found under $1"; exit 1; }
# shellcheck disable=SC2086
unformatted=$("$format" --dry-run -Werror $files 2>&1 | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error:.*/\1/p' | sort -u)
if [ -n "$unformatted" ]; then
  echo "$unformatted" | sed 's/$/: not formatted/'
  exit 1
fi
echo "$(echo "$files" | wc -l) files follow .clang-format"

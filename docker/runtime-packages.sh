#!/usr/bin/env bash
# Prints the Debian packages that provide the shared libraries the given binaries load (ldd),
# one per line: the runtime stage installs exactly these. A library ldd cannot resolve, or no
# package owns, is an error: the image would not run.
set -euo pipefail
libs=$(ldd "$@" | awk '/not found/ {print "MISSING " $1; next} /=> \// {print $3}' | sort -u)
if grep -q '^MISSING' <<<"$libs"; then
  echo "runtime-packages: unresolved libraries: $(grep '^MISSING' <<<"$libs" | tr '\n' ' ')" >&2
  exit 1
fi
for lib in $libs; do
  # Debian 12 is /usr-merged on disk but dpkg records each file where its package put it.
  real=$(readlink -f "$lib")
  pkg=""
  for candidate in "$lib" "$real" "${lib#/usr}" "/usr$lib" "${real#/usr}" "/usr$real"; do
    pkg=$(dpkg -S "$candidate" 2>/dev/null | head -1 | cut -d: -f1) && [ -n "$pkg" ] && break
  done
  if [ -z "$pkg" ]; then
    echo "runtime-packages: no package owns $lib" >&2
    exit 1
  fi
  echo "$pkg"
done | sort -u

#!/usr/bin/env bash
# Makes the Debian 12 base image (localhost/covplan-base:bookworm) without a registry:
# debootstrap --variant=minbase into a folder, tar, `podman import`. The tarball is cached in
# $COVPLAN_PODMAN_DIR, so only the first run downloads (from Debian's mirror, ~1-2 minutes).
# Run by build-local.sh after docker/podman-env.sh (PODMAN, storage in the work tree).
set -euo pipefail
: "${COVPLAN_PODMAN_DIR:?}" "${PODMAN:?}"
base_tar="$COVPLAN_PODMAN_DIR/debian-bookworm-minbase.tar"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
if ! $PODMAN image exists localhost/covplan-base:bookworm; then
  if [ ! -s "$base_tar" ]; then
    echo "base-image: debootstrap --variant=minbase bookworm from $mirror"
    rootfs="$COVPLAN_PODMAN_DIR/rootfs"
    rm -rf "$rootfs"
    debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$COVPLAN_PODMAN_DIR/debootstrap.log"
    # The same sources the image's apt-get will use; no caches in the image.
    echo "deb $mirror bookworm main" >"$rootfs/etc/apt/sources.list"
    echo "deb $mirror bookworm-updates main" >>"$rootfs/etc/apt/sources.list"
    echo "deb http://deb.debian.org/debian-security bookworm-security main" >>"$rootfs/etc/apt/sources.list"
    rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
    tar -C "$rootfs" -cf "$base_tar.tmp" . && mv "$base_tar.tmp" "$base_tar"
    rm -rf "$rootfs"
  fi
  echo "base-image: podman import -> localhost/covplan-base:bookworm"
  $PODMAN import --change 'CMD ["/bin/bash"]' "$base_tar" localhost/covplan-base:bookworm >/dev/null
fi

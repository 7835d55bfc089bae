# Sourced by docker/build-local.sh and deploy/test-kube-play.sh: podman with its storage in the
# work tree ($COVPLAN_PODMAN_DIR, default build/podman) and covplan's settings
# (docker/containers.conf), through podman's own environment variables, so podman-compose and
# every other podman call see the same images. The machine's configuration is left alone.
covplan_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export COVPLAN_PODMAN_DIR=${COVPLAN_PODMAN_DIR:-$covplan_root/build/podman}
mkdir -p "$COVPLAN_PODMAN_DIR"
export CONTAINERS_CONF=$covplan_root/docker/containers.conf
export CONTAINERS_STORAGE_CONF=$COVPLAN_PODMAN_DIR/storage.conf
cat >"$CONTAINERS_STORAGE_CONF" <<CONF
[storage]
driver = "overlay"
graphroot = "$COVPLAN_PODMAN_DIR/root"
runroot = "$COVPLAN_PODMAN_DIR/runroot"
CONF
export PODMAN=podman

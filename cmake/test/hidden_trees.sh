# Sourced by the tests that run an installed vrl on its own (install_test.sh, pip_test.sh): the
# source and build trees out of sight, under empty folders mounted over them in a private mount
# namespace of the test's own.

# Skips the test (exit 77) on a machine that allows no private mount namespace (not root).
need_mount_namespace() {  # TMP_DIR
  if ! unshare --mount --propagation private true 2> "$1/unshare.log"; then
    echo "SKIP: no private mount namespace here (unshare: $(cat "$1/unshare.log")); needs root"
    exit 77
  fi
}

# Runs SCRIPT with bash with SOURCE_DIR and BUILD_DIR hidden, in this namespace only.
run_with_trees_hidden() {  # SOURCE_DIR BUILD_DIR SCRIPT
  unshare --mount --propagation private bash -c '
    set -euo pipefail
    mount -t tmpfs -o size=1m vrl-hidden "$1"
    case "$2/" in "$1/"*) ;; *) mount -t tmpfs -o size=1m vrl-hidden "$2" ;; esac
    if [ -e "$1/models/arm.xml" ] || [ -e "$2/bin/vrl" ]; then echo "FAIL: the trees are not hidden"; exit 1; fi
    exec bash "$3"' hide "$1" "$2" "$3"
}

# Shared by the fault tests (sourced). Exit code 77 means "skipped" to ctest (SKIP_RETURN_CODE).
skip() {
  echo "SKIPPED: $*"
  exit 77
}
fail() {
  echo "FAILED: $*"
  exit 1
}
# Mounts a tmpfs of SIZE at DIR (root only). Returns 1 if that is not possible here.
mount_small_tmpfs() {
  local dir=$1 size=$2 options=${3:-}
  [[ $(id -u) -eq 0 ]] || return 1
  mkdir -p "$dir"
  mount -t tmpfs -o "size=$size${options:+,$options}" surfrec-test "$dir" 2> /dev/null
}
# Under CI a test that could run must run: skipping is allowed only where mounting is impossible.
skip_unless_possible() {
  if [[ ${CI:-} == true && $(id -u) -eq 0 ]]; then fail "$* (running as root under CI, so this must work)"; fi
  skip "$*"
}
# Files left in DIR, one per line.
files_in() { find "$1" -mindepth 1 -type f -printf '%f\n' | sort; }

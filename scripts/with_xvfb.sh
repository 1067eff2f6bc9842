#!/usr/bin/env bash
# Runs a command on a fresh virtual X display, then stops the display server:
#   scripts/with_xvfb.sh COMMAND [ARGS...]
# Xvfb chooses a free display number itself (-displayfd), so tests running in parallel never
# race for one (xvfb-run -a can). Exit code: the command's; 3 when Xvfb does not start.
set -uo pipefail
tmp="$(mktemp -d)"
Xvfb -displayfd 3 -screen 0 1024x768x24 -nolisten tcp 3>"$tmp/display" 2>"$tmp/xvfb.log" &
xvfb_pid=$!
cleanup() {
  kill "$xvfb_pid" 2>/dev/null
  wait "$xvfb_pid" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
for _ in $(seq 1 200); do
  [[ -s "$tmp/display" ]] && break
  kill -0 "$xvfb_pid" 2>/dev/null || break
  sleep 0.05
done
if [[ ! -s "$tmp/display" ]]; then
  echo "with_xvfb.sh: Xvfb did not start: $(cat "$tmp/xvfb.log")" >&2
  exit 3
fi
export DISPLAY=":$(head -n 1 "$tmp/display")"
"$@"
exit $?

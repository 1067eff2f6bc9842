#!/usr/bin/env bash
# Drives `coabstract view` with real X input events (xdotool, through the XTEST extension), on
# the display of scripts/with_xvfb.sh:
#   tests/host/view_keys.sh COABSTRACT SCENE OUT_DIR
# Presses S (style: pen) and P (screenshot 1), drags with the left button (orbit), presses P
# (screenshot 2), then Escape (quit). The viewer's output is in OUT_DIR/view.log; the
# screenshots are OUT_DIR/coabstract-view-0001.png and -0002.png. Exit code: the viewer's, or 4
# when a step times out.
set -uo pipefail
coab="$1" scene="$2" out="$3"
log="$out/view.log"
"$coab" view "$scene" --width 160 --height 120 --backend march-cpu --screenshot-dir "$out" \
  >"$log" 2>&1 &
viewer=$!
# Waits until the log holds `count` lines matching `pattern`.
wait_for() {
  local pattern="$1" count="$2"
  for _ in $(seq 1 600); do
    [[ $(grep -c -- "$pattern" "$log") -ge $count ]] && return 0
    kill -0 "$viewer" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}
fail() {
  echo "view_keys.sh: $1" >&2
  cat "$log" >&2
  kill "$viewer" 2>/dev/null
  exit 4
}
wait_for "^view: ready" 1 || fail "the viewer did not show a first frame"
window="$(xdotool search --sync --limit 1 --name '^coabstract view')" || fail "no viewer window"
xdotool windowfocus --sync "$window" || fail "cannot focus the viewer window"
xdotool key s
wait_for "^view: style pen" 1 || fail "S did not switch to pen"
xdotool key p
wait_for "^view: screenshot" 1 || fail "P did not take a screenshot"
# Each step its own call with a pause: the server then reports the pointer where the button goes
# down (chained in one call, the drag was not seen as one).
for step in "mousemove --window $window 60 60" "mousedown 1" "mousemove --window $window 80 60" \
            "mousemove --window $window 100 60" "mouseup 1"; do
  # shellcheck disable=SC2086
  xdotool $step
  sleep 0.1
done
xdotool key p
wait_for "^view: screenshot" 2 || fail "the second P did not take a screenshot"
xdotool key Escape
for _ in $(seq 1 200); do
  kill -0 "$viewer" 2>/dev/null || break
  sleep 0.05
done
kill -0 "$viewer" 2>/dev/null && fail "Escape did not quit"
wait "$viewer"
exit $?

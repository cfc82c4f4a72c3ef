#!/usr/bin/env bash
# The windowed end-to-end run: the real app under Xvfb on lavapipe (Vulkan on the CPU).
#
# Opens `isoblob --scene drop-blob` with ISOBLOB_E2E_LOG=1 (the app then prints its letterbox,
# the blob's position every 30 steps, and each grab and release), waits for the blob to rest
# on the floor, screenshots the window, drags the blob with xdotool to another place and lets
# go, screenshots again, and checks that the blob moved (in the log and in the pixels) and
# that the app still runs. Then it closes the window as a window manager would
# (WM_DELETE_WINDOW) and checks that the app exits with code 0.
#
# Needs: Xvfb, xdotool, ImageMagick, x11-utils, python3 and a Vulkan driver (Debian:
# apt-get install -y mesa-vulkan-drivers libvulkan1 xvfb xdotool imagemagick x11-utils).
# Screenshots and logs go to $ISOBLOB_E2E_OUT (default /tmp/isoblob-e2e).
# ISOBLOB_E2E_NO_BUILD=1 skips `cargo build --release`.
set -euo pipefail
cd "$(dirname "$0")/.."

OUT=${ISOBLOB_E2E_OUT:-/tmp/isoblob-e2e}
BIN=target/release/isoblob
SCENE=drop-blob
# Where the blob is dragged to, in world units (the box is 700 x 700, y up).
GOAL_X=150
GOAL_Y=420

fail() {
  echo "e2e-window: FAIL: $*" >&2
  for f in "$OUT/app.err" "$OUT/app.log"; do
    [ -s "$f" ] && { echo "--- last lines of $f:" >&2; tail -n 15 "$f" >&2; }
  done
  exit 1
}

for tool in Xvfb xdotool xdpyinfo import convert compare python3; do
  command -v "$tool" >/dev/null 2>&1 || fail "$tool not found: apt-get install -y mesa-vulkan-drivers libvulkan1 xvfb xdotool imagemagick x11-utils python3"
done
if [ "${ISOBLOB_E2E_NO_BUILD:-0}" != 1 ]; then
  cargo build --release --locked -p isoblob
fi
[ -x "$BIN" ] || fail "$BIN not built"
rm -rf "$OUT"
mkdir -p "$OUT"

APP=""
XVFB=""
cleanup() {
  [ -n "$APP" ] && kill "$APP" 2>/dev/null || true
  [ -n "$XVFB" ] && kill "$XVFB" 2>/dev/null || true
}
trap cleanup EXIT

# Xvfb picks a free display number and writes it to fd 3.
Xvfb -displayfd 3 -screen 0 1400x900x24 -nolisten tcp 3>"$OUT/display" 2>"$OUT/xvfb.log" &
XVFB=$!
for _ in $(seq 100); do
  [ -s "$OUT/display" ] && break
  sleep 0.1
done
[ -s "$OUT/display" ] || fail "Xvfb did not start (see $OUT/xvfb.log)"
export DISPLAY=":$(head -n1 "$OUT/display")"
xdpyinfo >/dev/null 2>&1 || fail "cannot reach the X server at $DISPLAY"
export ISOBLOB_E2E_LOG=1
export WGPU_BACKEND=${WGPU_BACKEND:-vulkan}

"$BIN" --scene "$SCENE" >"$OUT/app.log" 2>"$OUT/app.err" &
APP=$!
WID=$(timeout 60 xdotool search --sync --name '^isoblob' | head -n1) || fail "no isoblob window appeared within 60 s"
[ -n "$WID" ] || fail "no isoblob window appeared"

# The blob's last logged position, "X Y", and the step it was logged at.
last_position() { { grep -E '^e2e step [0-9]+ primitive 0 at ' "$OUT/app.log" || true; } | tail -n1 | awk '{print $3, $7, $8}'; }

# Wait until the blob rests (two log lines 30 steps apart at the same place, from step $1 on);
# sets REST_X and REST_Y.
wait_rest() {
  local prev="" now step x y
  for _ in $(seq 600); do
    kill -0 "$APP" 2>/dev/null || fail "the app exited while the blob was falling"
    now=$(last_position)
    if [ -n "$now" ] && [ "$now" != "$prev" ]; then
      read -r step x y <<<"$now"
      if [ -n "$prev" ] && [ "$step" -ge "$1" ]; then
        read -r _ px py <<<"$prev"
        if awk -v a="$y" -v b="$py" -v c="$x" -v d="$px" 'BEGIN { exit !((a - b) ^ 2 < 0.25 && (c - d) ^ 2 < 0.25) }'; then
          REST_X=$x
          REST_Y=$y
          return
        fi
      fi
      prev=$now
    fi
    sleep 0.1
  done
  fail "the blob did not come to rest within 60 s"
}

wait_rest 180
X0=$REST_X
Y0=$REST_Y
LB=$({ grep -E '^e2e letterbox ' "$OUT/app.log" || true; } | tail -n1)
[ -n "$LB" ] || fail "the app logged no letterbox"
read -r SCALE OX OY H <<<"$(awk '{print $4, $6, $7, $9}' <<<"$LB")"
# World point -> window pixel: x' = ox + x s, y' = oy + (H - y) s.
to_window() { awk -v x="$1" -v y="$2" -v s="$SCALE" -v ox="$OX" -v oy="$OY" -v h="$H" 'BEGIN { printf "%d %d\n", ox + x * s, oy + (h - y) * s }'; }
read -r WX0 WY0 <<<"$(to_window "$X0" "$Y0")"
read -r WX1 WY1 <<<"$(to_window "$GOAL_X" "$GOAL_Y")"
echo "e2e-window: blob rests at world ($X0, $Y0) = window ($WX0, $WY0); dragging it to world ($GOAL_X, $GOAL_Y) = window ($WX1, $WY1)"

# The colour at a window pixel of a screenshot, "R G B" in 0..255.
pixel() { convert "$1" -format "%[fx:int(255*p{$2,$3}.r)] %[fx:int(255*p{$2,$3}.g)] %[fx:int(255*p{$2,$3}.b)]" info:; }
# Water is blue (B well above R); the box's paper background is near white.
is_blob() { read -r r _ b <<<"$1"; [ $((b - r)) -gt 60 ]; }
is_background() { read -r r g b <<<"$1"; [ "$r" -gt 220 ] && [ "$g" -gt 220 ] && [ "$b" -gt 220 ]; }

import -window "$WID" "$OUT/before.png" || fail "screenshot failed"
C=$(pixel "$OUT/before.png" "$WX0" "$WY0")
is_blob "$C" || fail "before the drag, the pixel at the blob ($WX0, $WY0) is $C, not the blob's blue (see $OUT/before.png)"

xdotool mousemove --window "$WID" "$WX0" "$WY0"
sleep 0.5
xdotool mousedown 1
sleep 0.5
for k in $(seq 20); do
  read -r mx my <<<"$(awk -v k="$k" -v a="$WX0" -v b="$WY0" -v c="$WX1" -v d="$WY1" 'BEGIN { printf "%d %d\n", a + (c - a) * k / 20, b + (d - b) * k / 20 }')"
  xdotool mousemove --window "$WID" "$mx" "$my"
  sleep 0.1
done
sleep 2
xdotool mouseup 1
sleep 0.5
grep -qE '^e2e grab 0 at ' "$OUT/app.log" || fail "pressing on the blob did not grab it"
REL=$({ grep -E '^e2e release 0 at ' "$OUT/app.log" || true; } | tail -n1)
[ -n "$REL" ] || fail "releasing the mouse did not release the blob"
read -r RX RY <<<"$(awk '{print $5, $6}' <<<"$REL")"
awk -v x="$RX" -v y="$RY" -v gx="$GOAL_X" -v gy="$GOAL_Y" 'BEGIN { exit !((x - gx) ^ 2 + (y - gy) ^ 2 < 25 ^ 2) }' ||
  fail "the blob was released at ($RX, $RY), not near the cursor at ($GOAL_X, $GOAL_Y)"
echo "e2e-window: released at world ($RX, $RY)"

STEP_AT_RELEASE=$(last_position | awk '{print $1}')
wait_rest $((STEP_AT_RELEASE + 60))
X1=$REST_X
Y1=$REST_Y
kill -0 "$APP" 2>/dev/null || fail "the app is not running after the drag"
awk -v x="$X1" -v gx="$GOAL_X" 'BEGIN { exit !((x - gx) ^ 2 < 30 ^ 2) }' || fail "the blob came to rest at x = $X1, not under where it was dropped (x = $GOAL_X)"
read -r WX2 WY2 <<<"$(to_window "$X1" "$Y1")"
echo "e2e-window: the blob fell and rests at world ($X1, $Y1) = window ($WX2, $WY2)"

import -window "$WID" "$OUT/after.png" || fail "screenshot failed"
C=$(pixel "$OUT/after.png" "$WX0" "$WY0")
is_background "$C" || fail "after the drag, the old place ($WX0, $WY0) is $C, not the background (see $OUT/after.png)"
C=$(pixel "$OUT/after.png" "$WX2" "$WY2")
is_blob "$C" || fail "after the drag, the new place ($WX2, $WY2) is $C, not the blob's blue (see $OUT/after.png)"
DIFF=$(compare -metric AE "$OUT/before.png" "$OUT/after.png" null: 2>&1 || true)
echo "e2e-window: screenshots $OUT/before.png and $OUT/after.png differ in $DIFF pixels"

# Closes the window as a window manager does: a WM_DELETE_WINDOW client message.
close_window() {
python3 - "$WID" <<'PY' || fail "cannot send WM_DELETE_WINDOW"
import ctypes, sys
from ctypes import c_int, c_long, c_ulong, c_void_p, c_char_p
x = ctypes.cdll.LoadLibrary("libX11.so.6")
x.XOpenDisplay.restype = c_void_p
x.XOpenDisplay.argtypes = [c_char_p]
x.XInternAtom.restype = c_ulong
x.XInternAtom.argtypes = [c_void_p, c_char_p, c_int]
class ClientMessage(ctypes.Structure):
    _fields_ = [("type", c_int), ("serial", c_ulong), ("send_event", c_int), ("display", c_void_p),
                ("window", c_ulong), ("message_type", c_ulong), ("format", c_int), ("data", c_long * 5)]
class Event(ctypes.Union):
    _fields_ = [("xclient", ClientMessage), ("pad", c_long * 24)]
x.XSendEvent.argtypes = [c_void_p, c_ulong, c_int, c_long, ctypes.POINTER(Event)]
x.XFlush.argtypes = [c_void_p]
x.XCloseDisplay.argtypes = [c_void_p]
d = x.XOpenDisplay(None)
if not d:
    sys.exit("cannot open the display")
ev = Event()
ev.xclient.type = 33  # ClientMessage
ev.xclient.window = int(sys.argv[1])
ev.xclient.message_type = x.XInternAtom(d, b"WM_PROTOCOLS", 0)
ev.xclient.format = 32
ev.xclient.data[0] = x.XInternAtom(d, b"WM_DELETE_WINDOW", 0)
if not x.XSendEvent(d, int(sys.argv[1]), 0, 0, ctypes.byref(ev)):
    sys.exit("XSendEvent failed")
x.XFlush(d)
x.XCloseDisplay(d)
PY
}
# The blob was dragged, so the first close asks before discarding the change (the app logs
# it and stays open); closing again discards and quits.
close_window
sleep 2
kill -0 "$APP" 2>/dev/null || fail "the app quit without asking about the unsaved drag"
grep -q '^e2e asks before discarding' "$OUT/app.log" || fail "the app did not ask before discarding the unsaved drag"
close_window
for _ in $(seq 100); do
  kill -0 "$APP" 2>/dev/null || break
  sleep 0.1
done
kill -0 "$APP" 2>/dev/null && fail "the app did not exit within 10 s of closing its window"
set +e
wait "$APP"
RC=$?
set -e
APP=""
[ "$RC" -eq 0 ] || fail "the app exited with code $RC after its window was closed"
grep -qE '^e2e exit' "$OUT/app.log" || fail "the app did not log its exit"
grep -E '^e2e fps ' "$OUT/app.log" | tail -n1 | sed 's/^e2e /e2e-window: last rates: /'
echo "e2e-window: ok: blob dragged from ($X0, $Y0) to ($X1, $Y1), window closed, exit code 0"

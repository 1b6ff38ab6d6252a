#!/usr/bin/env bash
# Disk-full test: ACER on CartPole, 16 threads, a checkpoint every second, the run
# directory on a small tmpfs (default 40 MiB), so that a checkpoint (~20 MB with 16 full
# replays) soon no longer fits. Checks that the run
#   - exits with code 1,
#   - prints exactly one line with "No space left on device", naming a checkpoint file,
#   - leaves `latest` naming a checkpoint that passes `asyncrl inspect` (every CRC), with
#     no temporary and no checkpoint newer than it left behind;
# then frees space (remounts the tmpfs at 400 MiB) and checks that
#   - `asyncrl resume RUN` (30 s more) exits 0, and summary.json says solved and resumed.
# Needs to mount a tmpfs (root, or CAP_SYS_ADMIN); where it cannot, it says so and exits 0
# without testing anything (a line starting "disk_full_test: SKIP").
# Prints a one-line verdict; exits 1 on any failure.
#
#   scripts/disk_full_test.sh [--size 40m] [--threads 16] [--max-seconds 60]
set -uo pipefail
cd "$(dirname "$0")/.."
size=40m; threads=16; max_seconds=60
while [ $# -gt 0 ]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --max-seconds) max_seconds=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -x build/asyncrl ] || ./scripts/build.sh
bin=$(pwd)/build/asyncrl
logs=out/disk_full_test/$(date -u +%Y%m%d-%H%M%S)
mkdir -p "$logs"

mnt=$(mktemp -d /tmp/asyncrl-disk-full.XXXXXX)
if ! mount -t tmpfs -o size="$size" tmpfs "$mnt" 2>"$logs/mount.err"; then
  rmdir "$mnt"
  echo "disk_full_test: SKIP: cannot mount a tmpfs ($(head -n 1 "$logs/mount.err"); needs root)"
  exit 0
fi
cleanup() { umount "$mnt" 2>/dev/null; rmdir "$mnt" 2>/dev/null; }
trap cleanup EXIT
run=$mnt/run
fail() { echo "disk_full_test: FAIL: $*"; echo "  (logs in $logs)"; exit 1; }

# ---- train until a checkpoint no longer fits ----
# past solving (stop_on_target off: the run records that it solved, at ~0.5 s, and goes on
# filling the disk with checkpoints until max_seconds)
"$bin" train configs/cartpole_acer.yaml --threads "$threads" --set checkpoint.every_seconds=1 \
  --set runtime.stop_on_target=false --max-seconds "$max_seconds" --run-dir "$run" --plain >"$logs/train.out" 2>"$logs/train.err"
code=$?
[ "$code" -eq 1 ] || fail "train exited with $code, expected 1 (the disk should have filled within $max_seconds s)"
lines=$(grep -c "No space left on device" "$logs/train.err")
[ "$lines" -eq 1 ] || fail "$lines stderr lines say 'No space left on device', expected exactly 1"
line=$(grep "No space left on device" "$logs/train.err")
grep -q "cannot write '$run/checkpoints/ckpt-[0-9]*\.bin'" <<<"$line" || fail "the line does not name a checkpoint file: $line"

# ---- the checkpoint `latest` names is intact, and nothing partial is left ----
[ -f "$run/checkpoints/latest" ] || fail "no checkpoints/latest"
latest=$(head -n 1 "$run/checkpoints/latest")
[[ "$latest" =~ ^ckpt-([0-9]+)\.bin$ ]] || fail "latest names '$latest'"
latest_steps=${BASH_REMATCH[1]}
"$bin" inspect "$run/checkpoints/$latest" >"$logs/inspect.out" 2>&1 || fail "checkpoint $latest does not verify (see inspect.out)"
for f in "$run"/checkpoints/* "$run"/checkpoints/.[!.]*; do
  [ -e "$f" ] || continue
  name=$(basename "$f")
  [ "$name" = latest ] && continue
  [[ "$name" =~ ^ckpt-([0-9]+)\.bin$ ]] || fail "left in checkpoints/: $name"
  [ "${BASH_REMATCH[1]}" -le "$latest_steps" ] || fail "$name is newer than latest ($latest)"
done

# ---- free space, resume to solved ----
mount -o remount,size=400m "$mnt" || fail "cannot remount the tmpfs larger"
"$bin" resume "$run" --max-seconds $((max_seconds + 30)) --plain >"$logs/resume.out" 2>"$logs/resume.err"
code=$?
[ "$code" -eq 0 ] || fail "resume exited with $code: $(tail -n 1 "$logs/resume.err")"
grep -q '"solved": true' "$run/summary.json" || fail "the resumed run is not solved (summary.json)"
grep -q '"resumed": true' "$run/summary.json" || fail "summary.json does not say resumed"
echo "disk_full_test: PASS: exit 1 with one line ($line), latest $latest intact, resumed and solved"

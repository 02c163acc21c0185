#!/usr/bin/env bash
# Security (issue 11), against the real `arkiosk run` under arkiosk-emulate:
#   - it has no network socket at all, and listens on nothing (ss, as docs/security.md does);
#   - every file descriptor it holds matches a row of docs/security.md's list of what it
#     opens (the patterns between its open-files markers), so the list stays true;
#   - a configuration file or a state directory or document that another user could
#     have written is refused, with a message that names it, and nothing is written.
# usage: security_test.sh ARKIOSK ARKIOSK_EMULATE SECURITY_MD
set -u
arkiosk=$1
emulate=$2
doc=$3
source "$(dirname "$0")/../lib/cli_assert.sh"
source "$(dirname "$0")/../lib/run_config.sh"
work=$(mktemp -d)
trap 'rm -rf "$work" "$out" "$err"' EXIT
mkdir -p "$work/frames"

write_headless_run_config "$work/arkiosk.toml" "$work/state" "$work/frames"

# Started with only the standard streams: whatever else ctest or the shell holds open
# would otherwise be inherited and show in the list below as if the appliance opened it.
(
  for fd in $(ls /proc/$BASHPID/fd); do [ "$fd" -gt 2 ] && eval "exec $fd>&-"; done
  exec "$emulate" --camera table -- "$arkiosk" --config "$work/arkiosk.toml" run
) >"$out" 2>"$err" &
runner=$!
pid=""
# Waits for "tracker: connected, SERIAL (frame N)" in the log: a wait, not a check (N
# differs every run), and --events would hold one more descriptor than the list below.
for _ in $(seq 1 600); do
  [ -z "$pid" ] && pid=$(pgrep -n -f "^$arkiosk --config $work/arkiosk.toml run" || true)
  [ -n "$pid" ] && [ -e "$work/frames/f-00020.png" ] && grep -q "tracker: connected" "$err" && break
  sleep 0.1
done
if [ -z "$pid" ]; then echo "FAIL: the appliance did not come up"; tail -20 "$err"; kill -TERM "$runner"; exit 1; fi
echo "the appliance runs as pid $pid"

# The network: what ss sees of the process.
ss -H -a -n -p >"$work/ss-all" 2>/dev/null
grep -F "pid=$pid," "$work/ss-all" | awk '{print $1}' | sort | uniq -c | sed 's/^/  sockets of the appliance: /'
inet=$(grep -F "pid=$pid," "$work/ss-all" | awk '$1 !~ /^(u_str|u_dgr|u_seq|nl)$/' | wc -l)
[ "$inet" -eq 0 ] && echo "ok: it has no network socket (only Unix and netlink ones)" \
  || { echo "FAIL: it has $inet network sockets:"; grep -F "pid=$pid," "$work/ss-all" | awk '$1 !~ /^(u_|nl)/'; failures=$((failures + 1)); }
ss -H -l -n -p -t -u -w -S >"$work/ss-listen" 2>/dev/null
listening=$(grep -cF "pid=$pid," "$work/ss-listen")
[ "$listening" -eq 0 ] && echo "ok: ss -ltuwS lists no port of it (TCP, UDP, raw, SCTP)" \
  || { echo "FAIL: it listens:"; grep -F "pid=$pid," "$work/ss-listen"; failures=$((failures + 1)); }

# Every descriptor against the documented list.
mapfile -t patterns < <(sed -n '/<!-- open-files:begin -->/,/<!-- open-files:end -->/p' "$doc" |
  sed -n 's/^| `\([^`]*\)`.*/\1/p')
echo "docs/security.md lists ${#patterns[@]} patterns"
[ "${#patterns[@]}" -ge 5 ] || { echo "FAIL: no list of open files found in $doc"; failures=$((failures + 1)); }
undocumented=0
declare -A seen=()
for fd in /proc/"$pid"/fd/*; do
  target=$(readlink "$fd" 2>/dev/null) || continue
  # Standard input, output and error are the caller's (the journal, under systemd).
  [ "${fd##*/}" -le 2 ] && { echo "  fd ${fd##*/} -> $target  (a standard stream, given by the caller)"; continue; }
  # One line per kind: numbered sockets, pipes and per-run paths look alike.
  kind=$(sed -E 's/\[[0-9]+\]/[N]/; s/[0-9]+$/N/' <<<"$target")
  matched=""
  for p in "${patterns[@]}"; do
    # shellcheck disable=SC2053  # the pattern is a glob on purpose
    [[ $target == $p ]] && { matched=$p; break; }
  done
  if [ -z "$matched" ]; then
    echo "FAIL: fd ${fd##*/} -> $target is not in docs/security.md"; undocumented=$((undocumented + 1))
  elif [ -z "${seen[$kind]:-}" ]; then
    seen[$kind]=1
    echo "  fd ${fd##*/} -> $target  (listed as $matched)"
  fi
done
[ "$undocumented" -eq 0 ] && echo "ok: every descriptor it holds is in docs/security.md's list" || failures=$((failures + 1))
kill -TERM "$runner"
wait "$runner"

# Files another user could have written.
cp "$work/arkiosk.toml" "$work/open.toml"
chmod 0666 "$work/open.toml"
run 2 "a world-writable configuration file is refused" -- "$arkiosk" --config "$work/open.toml" run --max-s 1
says "$err" "configuration file $work/open.toml is writable by every user (mode 0666); refused: make it writable by its owner only (chmod o-w)" \
  "the message names it and its mode"
chmod 0644 "$work/open.toml"
chmod 0777 "$work/state"
before=$(ls -A "$work/state" | sort | tr '\n' ' ')
run 1 "a world-writable state directory is refused" -- "$arkiosk" --config "$work/open.toml" run --max-s 1
says "$err" "state.dir: state directory $work/state is writable by every user (mode 0777); refused: make it writable by its owner only (chmod o-w)" \
  "the message names it"
[ "$(ls -A "$work/state" | sort | tr '\n' ' ')" = "$before" ] && echo "ok: and nothing in it changed" \
  || { echo "FAIL: the state directory changed"; failures=$((failures + 1)); }
chmod 0755 "$work/state"
if [ "$(id -u)" -eq 0 ]; then
  printf '{"arkiosk_state": 1, "kind": "pointer_calibration", "schema": 1, "saved_unix_ns": 1, "data": {"tip_in_receiver_m": [0, 0, 0.15]}}\n' \
    >"$work/state/pointer.json"
  chown 4242:4242 "$work/state/pointer.json"
  run 0 "a state document owned by another user is refused, and the appliance still comes up" -- \
    "$emulate" --camera table -- "$arkiosk" --config "$work/open.toml" run --max-s 3
  says "$err" "calibration: pointer: unreadable (state document $work/state/pointer.json is owned by uid 4242; refused: it must belong to root or to uid $(id -u), which runs arkiosk); manipulation off" \
    "the log names it and its owner, and the pointer counts as unreadable"
  [ -e "$work/state/pointer.json" ] && ! ls "$work/state" | grep -q corrupt && echo "ok: the document is left where it is, not set aside" \
    || { echo "FAIL: the refused document was moved"; failures=$((failures + 1)); }
else
  echo "SKIP: giving a file to another user needs root (the owner check is not tried)"
fi
finish || exit 1
# A part not tried is a skip ctest shows (SKIP_RETURN_CODE 77), not a pass.
[ "$(id -u)" -eq 0 ] || exit 77

# Shared assertions for the shell tests that run arkiosk as a user would. Source it
# after setting nothing; it defines $out and $err (the last command's stdout and
# stderr), a failure count, and:
#   run WANT_EXIT DESCRIPTION -- COMMAND...   runs COMMAND, checks its exit code
#   contains FILE TEXT DESCRIPTION            FILE holds TEXT
#   json_true FILE PYTHON_EXPR DESCRIPTION    the expression over j (FILE as JSON) is true
#   event_true FILE PYTHON_EXPR DESCRIPTION   the expression over an event stream holds
#                                             (tests/lib/events.py: e, of(TYPE, **FIELDS))
#   event_value FILE PYTHON_EXPR              prints the expression's value
#   finish                                    prints the count; the exit status says it all
failures=0
out=$(mktemp) err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT

run() {
  local want=$1 what=$2
  shift 3
  "$@" >"$out" 2>"$err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $what: exit $got, expected $want"; tail -5 "$err"; failures=$((failures + 1))
  else
    echo "ok: $what (exit $got)"
  fi
}

contains() {
  if grep -qF -- "$2" "$1"; then echo "ok: $3"; else
    echo "FAIL: $3: '$2' not in output:"; tail -5 "$1"; failures=$((failures + 1)); fi
}

json_true() {
  if python3 -c "import json, sys; j = json.load(open(sys.argv[1])); sys.exit(0 if ($2) else 1)" "$1" 2>/dev/null; then
    echo "ok: $3"
  else
    echo "FAIL: $3: not true: $2"; head -c 600 "$1"; echo; failures=$((failures + 1))
  fi
}

events_py=$(dirname "${BASH_SOURCE[0]}")/events.py

event_true() {
  if python3 "$events_py" "$1" true "$2"; then echo "ok: $3"; else
    echo "FAIL: $3: not true of the events in $(basename "$1"): $2"; failures=$((failures + 1)); fi
}

event_value() { python3 "$events_py" "$1" value "$2"; }

finish() {
  echo "$failures failed"
  [ "$failures" -eq 0 ]
}

# Shared assertions for the shell tests that run arkiosk as a user would. Source it
# after setting nothing; it defines $out and $err (the last command's stdout and
# stderr), a failure count, and:
#   run WANT_EXIT DESCRIPTION -- COMMAND...   runs COMMAND, checks its exit code
#   says FILE MESSAGE DESCRIPTION             a line of FILE is MESSAGE, whole, once a log
#                                             line's "[time] [logger] [level] " is taken off
#                                             (tests/lib/says.py); else the closest lines
#   said FILE MESSAGE                         the same, silent: for waiting on a message
#   contains FILE TEXT DESCRIPTION            FILE holds TEXT: only for files that are not
#                                             messages (a unit's settings in meta_layer/)
#   json_true FILE PYTHON_EXPR DESCRIPTION    the expression over j (FILE as JSON) is true
#   help_true FILE PYTHON_EXPR DESCRIPTION    the expression over s (FILE as --help output:
#                                             table title to the names in it) is true
#                                             (tests/lib/help.py)
#   toml_true FILE PYTHON_EXPR DESCRIPTION    the same over t (FILE as TOML)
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

says_py=$(dirname "${BASH_SOURCE[0]}")/says.py

# What arkiosk says is the product: a check of it matches the whole message, so that a
# message cut short, or a wrong one that holds the right words, fails.
says() {
  local name=$1  # for the FAIL line: the last command's stdout or stderr, else the file
  [ "$1" = "$out" ] && name=stdout; [ "$1" = "$err" ] && name=stderr
  python3 "$says_py" "$1" "$2" "$3" "$name" || failures=$((failures + 1))
}

said() { python3 "$says_py" "$1" "$2"; }

# A substring of a file that is not a message (meta_layer/check_layer.sh: the lines of a
# systemd unit and a udev rule). Not for what arkiosk prints: use says.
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

toml_true() {
  if python3 -c "import sys, tomllib; t = tomllib.load(open(sys.argv[1], 'rb')); sys.exit(0 if ($2) else 1)" "$1" 2>/dev/null; then
    echo "ok: $3"
  else
    echo "FAIL: $3: not true: $2"; head -c 600 "$1"; echo; failures=$((failures + 1))
  fi
}

help_py=$(dirname "${BASH_SOURCE[0]}")/help.py

# A --help is read as its tables of names, so that a name counts only where it is listed,
# not wherever its letters appear (in a description, or inside a longer name).
help_true() { python3 "$help_py" "$1" "$2" "$3" || failures=$((failures + 1)); }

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

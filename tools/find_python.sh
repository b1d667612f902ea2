#!/usr/bin/env bash
# Print the path of a working interpreter for Python version $1 (e.g. 3.13), or nothing.
# A pyenv shim can exist on PATH yet refuse to run, so each candidate is actually run.
v="$1"
for cand in "python$v" "$HOME/.pyenv/versions/$v"*/bin/"python$v" "/usr/bin/python$v" "/usr/local/bin/python$v"; do
    if out=$("$cand" -c 'import sys; print(sys.executable)' 2>/dev/null); then
        echo "$out"; exit 0
    fi
done
exit 1

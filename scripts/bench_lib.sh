# Shared by the bench scripts (sourced, never run).
# best_of CMD...: prints "wall cpu": the least wall and least CPU (user+sys)
# seconds of $REPEAT runs of CMD.
best_of() {
  local tfile all=""
  tfile=$(mktemp)
  for _ in $(seq "$REPEAT"); do
    /usr/bin/time -f "%e %U %S" -o "$tfile" "$@" >/dev/null 2>&1
    all+="$(tail -1 "$tfile")"$'\n'
  done
  rm -f "$tfile"
  printf '%s' "$all" | awk 'NF==3 { c = $2 + $3; if (w == "" || $1 < w) w = $1; if (m == "" || c < m) m = c }
                           END { printf "%.2f %.2f\n", w, m }'
}

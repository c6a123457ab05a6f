# The closing line of `make test`: the tests passed and failed over every runner's result lines
# in the log (cargo test's `test result:`, nextest's `Summary`, pytest's last line).
/^test result:/ { p += $4; f += $6 }
/^ *Summary \[/ {
  for (i = 1; i < NF; i++) {
    if ($(i + 1) ~ /^passed/) p += $i
    if ($(i + 1) ~ /^failed/) f += $i
  }
}
/^(=+ )?[0-9]+ (passed|failed).* in [0-9.]+s/ {
  for (i = 1; i < NF; i++) {
    if ($(i + 1) ~ /^passed/) p += $i
    if ($(i + 1) ~ /^failed/) f += $i
  }
}
END { printf "tests: %d passed, %d failed\n", p, f; exit (f > 0) }

\ accumulate: write the running sum (mod 2^18) of the words from `in` to `out`.
needs in
needs out
: main
  in b!  out a!  0
  begin @b . + dup ! again

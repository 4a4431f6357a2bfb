\ square: read x from `in`, write the low 18 bits of x*x to `out`,
\ using eighteen +* multiply steps (ISA.md section 3).
needs in
needs out
: main
  begin
    in b! @b  dup a! 0      \ S = x (multiplicand), A = x (multiplier), T = 0
    17 for +* unext         \ T:A = x * x
    drop drop a             \ the low half
    out b! !b
  again

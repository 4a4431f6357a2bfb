\ min: one of the four min-search cores. Per pixel it takes its 4 values
\ (disparities `base` .. `base`+3) from `in`, passes the `fwd` values behind
\ them on to `out` at once, so the stream never waits for a comparison, then
\ takes the running best from upstream (disparity, value; or 0, 0x1FFFF when
\ `fresh`), compares its 4 values and sends disparity and value to `out`.
\ A value replaces the best only when best - value - 1 >= 0 in 18 bits
\ (strictly smaller), so the smallest disparity wins ties.
needs in
needs out
needs fresh
needs base
needs fwd
: main
  in b!
  begin
    ' vals a!  @b !+ @b !+ @b !+ @b !+
    out a!  [if] fwd  fwd -1 . + for @b ! unext  [then]
    [if] fresh  0 0x1FFFF  [else]  @b @b  [then]        \ disparity best (T = best)
    ' vals a!
    @+ dup >r inv over . + -if drop r> drop else drop drop drop base r> then
    @+ dup >r inv over . + -if drop r> drop else drop drop drop base 1 . + r> then
    @+ dup >r inv over . + -if drop r> drop else drop drop drop base 2 . + r> then
    @+ dup >r inv over . + -if drop r> drop else drop drop drop base 3 . + r> then
    out a!  over ! ! drop
  again
: vals 0 , 0 , 0 , 0 ,

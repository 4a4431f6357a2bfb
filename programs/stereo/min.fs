\ min: one of the four min-search cores. Per pixel it drops `skip` pixel
\ words (P15 passes its pixels on to the first core), takes the running best
\ value and disparity from upstream (or starts at 0x1FFFF, 0 when `fresh`),
\ compares its 4 values, disparities `base` .. `base`+3, sends the disparity
\ and then the best value to `out`, then passes on the `fwd` values behind its own.
\ A value replaces the best only when best - value - 1 >= 0 in 18 bits
\ (strictly smaller), so the smallest disparity wins ties.
needs in
needs out
needs skip
needs fresh
needs base
needs fwd
: main
  in b!  out a!
  begin
    skip if dup -1 + for @b drop unext then drop
    fresh if drop 0 0x1FFFF else drop @b @b then       \ best idx (T = best)
    @b dup >r inv over + -if drop r> drop else drop drop drop base r> then
    @b dup >r inv over + -if drop r> drop else drop drop drop base 1 + r> then
    @b dup >r inv over + -if drop r> drop else drop drop drop base 2 + r> then
    @b dup >r inv over + -if drop r> drop else drop drop drop base 3 + r> then
    over ! ! drop
    fwd if dup -1 + for @b ! unext then drop
  again

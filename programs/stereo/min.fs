\ min: one of the four min-search cores. Per pixel it drops `skip` pixel
\ words (P15 passes its pixels on to the first core), takes the running best
\ (value, disparity) from upstream (or starts at 0x1FFFF, 0 when `fresh`),
\ compares its 4 values (disparities `base` .. `base`+3; a value replaces the
\ best only when strictly smaller, so the smallest disparity wins ties), sends
\ best and disparity to `out`, then passes on the `fwd` values behind its own.
\ Comparison: the sign of (value - best) in 18 bits.
needs in
needs out
needs skip
needs fresh
needs base
needs fwd
: main
  begin
    in b!
    skip if dup -1 + for @b drop unext then drop
    fresh if drop 0x1FFFF 0 else drop @b @b then
    ' idx a! ! ' best a! !
    base  3 for
      @b  ' best a! @  inv 1 + over +
      -if drop !+ dup ! else drop drop then
      1 +
    next drop
    ' idx a! @ ' best a! @
    out a! ! !
    fwd if dup -1 + for @b ! unext then drop
  again
: best 0 ,
: idx 0 ,

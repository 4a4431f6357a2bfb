\ minstripe: "Min Stripe". Takes the 12 tile counts of each of the 4 bands
\ from `in` and adds them into the 12 stripe totals; with `tiles` 1 it also
\ passes each tile count on to `out` (48 values a frame). After the 4th band
\ it sends the winner stripe, 0 to 11 (the host numbers them 1 to 12), to
\ `out`; the scan clears each total as it reads it.
\ Winner: the smallest total, scanning stripes 6 .. 12 and then 1 .. 5 with a
\ strictly-smaller test, so ties go to stripe 6, just left of the centre
\ (nearly straight ahead), then rightwards.
needs in
needs out
needs tiles
: main
  begin
    in b!
    3 for
      ' tot a!  11 for  @b  [if] tiles dup out b! !b in b! [then]  @ . + !+  next
    next
    ' best b!  0x1FFFF !b
    ' tot5 a!  0 5  6 for cand next
    ' tot a!  drop 0  4 for cand next
    drop  out b! !b
  again
\ One candidate: ( k idx -- k+1 idx' ) with the best value at B; the total
\ at A is read, cleared, and A moves on.
: cand  @ 0 !+  @b over inv + -if drop drop else drop !b >r drop r> dup then 1 . + ;
: best 0 ,
: tot zeros 5
: tot5 zeros 7

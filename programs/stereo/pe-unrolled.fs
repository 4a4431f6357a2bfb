\ pe-unrolled: pe.fs with the left phase's three rows written out instead of
\ a `2 for ... next` loop, which saves the loop's count, its `next` and the
\ padding of its words: 2.1 % of the chain-winner SAD frame. The rest is pe.fs
\ as it is (its comment below). SAD only: with `sq` 1 the squared cost does
\ not fit beside the three copies (more than 64 words, which the assembler
\ refuses).
\
\ pe: one processing element of the 16-PE wavefront chain (paper, Algorithm 1).
\
\ Per column step, with j = `j` (this PE's disparity):
\   right phase: take the new right column from `rin` (top row first), pass
\     the old one on to `succ` in the same order, keep the new one (`col`
\     holds it bottom row first);
\   left phase: for each row, bottom first as the left camera core sends
\     them, take the left pixel from `lin`, pass it on, and add cost(L, R):
\     the column sum CSSD;
\   window: SAD = CSSD(n-1) + CSSD(n) + CSSD(n+1), keeping the last two CSSDs;
\   delivery: pass on the `j` values from upstream, then send our own; or,
\     when `wta` is 1, take the running winner (disparity, value) from
\     upstream (P0 starts from 0, 0x1FFFF), put ours in its place when it is
\     strictly smaller (best - SAD - 1 >= 0), and send the winner on: the
\     winner-takes-all search then runs in the chain and no min cores are needed.
\ The cost is |L - R| when `sq` is 0 (SAD) and (L - R)^2 / 2 when it is 1
\ (SSD, paper eq. 4). Sums wrap modulo 2^18.
\ P0 has `rin` and `lin` on the two camera cores; the others have both on the
\ previous PE. `fwd` is 0 on P15, which passes no pixels on: its `succ` is
\ the first min-search core, which takes only the 16 values.
needs rin
needs lin
needs succ
needs j
needs sq
needs fwd
needs wta
: main
  begin
    rin b! @b @b @b  ' col a! @+ @+ @+
    [if] fwd succ b! !b !b !b [else] drop drop drop [then]
    ' col a! !+ !+ !+
    ' col a!  0
    lin b! @b  [if] fwd dup succ b! !b [then]  @+  inv . + cost  +
    lin b! @b  [if] fwd dup succ b! !b [then]  @+  inv . + cost  +
    lin b! @b  [if] fwd dup succ b! !b [then]  @+  inv . + cost  +
    @+ @  ' c1 a!  dup !+ +  over ! . +
    succ a!  rin b!
    [if] wta
      >r  [if] j @b @b [else] 0 0x1FFFF [then]
      r> dup >r inv over . + -if drop r> drop else drop drop drop j r> then
      over ! ! drop
    [else]
      j if dup -1 . + for @b ! unext then drop
      !
    [then]
  again
[if] sq
\ (L - R)^2 / 2 from x = L + ~R = L - R - 1, with eighteen +* steps; A is
\ saved on the return stack.
: cost  1 . + -if inv 1 . + then  a >r  dup a! 0  17 for +* unext  drop drop a 2/  r> a! ;
[else]
\ |L - R| from x = L + ~R = L - R - 1.
: cost  -if inv ; then 1 . + ;
[then]
: col 0 , 0 , 0 ,
: c1 0 , 0 ,

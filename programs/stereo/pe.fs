\ pe: one processing element of the 16-PE wavefront chain (paper, Algorithm 1).
\
\ Per column step, with j = `j` (this PE's disparity):
\   right phase: for each of the 3 rows (top first) take the new right pixel
\     from `rin`, pass the old one on to `succ`, keep the new one;
\   left phase: for each row take the left pixel from `lin`, pass it on, and
\     add cost(L, R) over the column: the column sum CSSD;
\   window: SAD = CSSD(n-1) + CSSD(n) + CSSD(n+1), keeping the last two CSSDs;
\   delivery: pass on the `j` values from upstream, then send our own.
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
: main
  begin
    ' col a!
    2 for  rin b! @b  @ over !+  [if] fwd succ b! !b [else] drop [then]  next
    ' col a!  0
    2 for  lin b! @b  [if] fwd dup succ b! !b [then]  @+  inv + cost  +  next
    @+ @  ' c1 a!  dup !+ +  over ! +
    succ a!  rin b!
    j if dup -1 + for @b ! unext then drop
    !
  again
[if] sq
\ (L - R)^2 / 2 from x = L + ~R = L - R - 1, with eighteen +* steps; A is
\ saved on the return stack.
: cost  1 + -if inv 1 + then  a >r  dup a! 0  17 for +* unext  drop drop a 2/  r> a! ;
[else]
\ |L - R| from x = L + ~R = L - R - 1.
: cost  -if inv ; then 1 + ;
[then]
: col 0 , 0 , 0 ,
: c1 0 , 0 ,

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
\ previous PE. P15's `succ` is the first min-search core, which drops pixels.
needs rin
needs lin
needs succ
needs j
needs sq
: main
  begin
    ' col a!
    2 for  rin b! @b  @ over !+  succ b! !b  next
    ' col a!  0
    2 for  lin b! @b dup succ b! !b  @+  inv +  sq if drop sd else drop ad then  +  next
    @+ @  ' c1 a!  dup !+ +  over ! +
    succ a!  rin b!
    j if dup -1 + for @b ! unext then drop
    !
  again
\ |d| from x = L - R - 1 (DB001 arithmetic: L + ~R).
: ad  -if inv ; then 1 + ;
\ (L - R)^2 / 2 with eighteen +* steps; A is saved on the return stack.
: sd  1 + -if inv 1 + then  a >r  dup a! 0  17 for +* unext  drop drop a 2/  r> a! ;
: col 0 , 0 , 0 ,
: c1 0 , 0 ,

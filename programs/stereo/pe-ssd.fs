\ pe-ssd: the streaming PE of the chain-winner mapping for SSD alone
\ (`placement-wta-ssd.json`), what `pe-stream.fs` with `sq` 1 computes, in
\ fewer opcodes: 184 a pixel against 214, 51 of 64 words. SSD only
\ (`only sq 1`: under SAD the feed sends no winner and the pixels come
\ scaled by 16).
\
\ Each pixel it takes from `prev` and passes on to `succ`, as pe-stream.fs:
\   the right column s0 s1 s2 (rows y-2, y-1, y); it passes on the column of
\   the pixel before, which waits on the return stack, s0 on top;
\   the left pixels nL0 nL1 nL2 (rows y, y-1, y-2, negated by the feed);
\   the winner, two words: disparity then SSD. The PE passes on its own,
\   disparity `j`, when its SSD is less, else the one it took (the smaller
\   disparity on a tie); the first PE's comes from the feed.
\ A row's cost is floor(d*d/2), d = s + nL, made by `square`: |d| in A, the
\ multiplicand 128|d| in S under a 0 in T, then eight multiply steps written
\ out (`. +*`, each after a `.`: a `+*` after an opcode that changed T is a
\ carry hazard) with no loop count to set; the product's high half is the
\ cost. A is put back on `succ` at the end. The data stack holds the window's
\ last two column sums under the pixel's work.
\
\ Every PE runs this same loop, so a word read at a place in it is passed on
\ where the next PE reads it; the chain waits least when each word is passed
\ on the same number of opcodes after it is taken. Here the column's lags are
\ 6 to 10 (the new column and nL0 are taken before the old column goes),
\ nL0's 10, nL1's and nL2's 2 (passed on as they come: holding them to match
\ the others costs more opcodes than it saves waiting), the winner's 10 to 13.
\ With `fwd` 0 (the last PE) nothing is passed on but the winner.
needs prev
needs succ
needs j
needs fwd
only sq 1
: main
  prev b!  succ a!
  [if] fwd 0 >r 0 >r 0 >r [then]  0 0  pixel ;
\ square ( s -- q ): takes the row's left pixel (and passes it on),
\ q = floor((s+nL)^2/2); `sqd` ( d -- q ) with d made
: square
  @b [if] fwd dup ! [else] . [then] +
: sqd
  -if inv 1 . + then
  dup a! 2* 2* 2* 2* 2* 2* 2*  0
  . +* . +* . +* . +* . +* . +* . +* . +*  a! drop a succ a! ;
: pixel
  @b @b @b @b  [if] fwd r> ! r> ! r> ! dup ! over >r [then] . +  sqd
  [if] fwd over >r [then] >r  square  r> . +
  [if] fwd over >r [then] >r  square  r> . +
  dup >r over >r  . + . +
  @b over inv . @b dup >r +
  -if drop ! drop r> !  r> r> pixel ; then
  drop drop j ! ! r> drop  r> r> pixel ;

\ pe-stream: a PE of the chain-winner mapping (`placement-wta-stream.json`)
\ that keeps nothing in RAM and runs in step with its neighbours.
\
\ Every PE of a chain runs this same program, so a PE reads each word of a
\ pixel at the same place in its loop as its successor reads the word it
\ passes on. When every word is passed on the same number of opcodes after
\ it is taken (the word's lag), each PE runs that many steps behind the one
\ before it and nobody waits. When the lags differ, the differences add up
\ along the first eight PEs of the chain: lags 2 for the column and the left
\ pixels and 11 for the winner cost the first draft of this PE 55 steps of
\ waiting a pixel (150 steps a pixel for 95 opcodes). Here the lags are 6 to
\ 10, and a PE waits about 20 (102 steps a pixel for 82 opcodes).
\
\ What a PE takes from `prev` and passes on to `succ`, each pixel:
\   the right column s0 s1 s2 (rows y-2, y-1, y): it takes the new column
\     and passes on the one of the pixel before (so the column reaches PE j
\     j pixels late, which makes PE j's disparity j); the old column waits
\     on the return stack, s0 on top, pushed as the rows use it;
\   the left pixels L0 L1 L2 (rows y, y-1, y-2), taken one a row and passed on
\     once the row's difference is made: PE j pairs its new column with them;
\   the winner u: the complement of a key, 16 x SAD + disparity, the least
\     key of the PEs before it. A PE passes on the complement of its own key
\     when that is less, else u; the least key wins, and the smallest
\     disparity on a tie, as in pe.fs. With `j` 0 the first PE takes no
\     winner: its u is the complement of the largest key.
\ The pixels come scaled by 16 (camin16.fs) and the left ones negated
\ (feed.fs), so a row's cost |16R - 16L| is the sum itself or its negation
\ (no +1 on either side), and the window sum is already 16 x SAD. Both
\ stacks hold the rest:
\ D holds the window's last two column sums under the pixel's work, R the
\ old column, a running sum, the left pixel until it is passed on and the
\ winner until it is passed on. 45 of 64 words.
\ With `sq` 1 it is the PE for SSD (`ssd-synthetic-wta-stream.json`): the
\ pixels come unscaled, a row's cost is floor(d*d/2) as in pe.fs, made by
\ `sqr` in 8 multiply steps (the multiplicand 128|d|, so the product's high
\ half is the cost), and the winner is two words, disparity then SSD, as
\ dout.fs takes them (the sums do not fit a key), the first PE's from the
\ feed. 62 of 64 words.
\ With `fwd` 0 (the last PE) nothing is passed on but the winner.
needs prev
needs succ
needs j
needs fwd
needs sq
: main
  prev b!  succ a!
  0 >r 0 >r 0 >r 0 >r  0 0 0  tail ;
  [if] sq [else]
  begin
    drop r> !
  [then]
: tail
    drop r>
    @b @b @b @b
    r> [if] fwd ! [else] drop [then]
    r> [if] fwd ! [else] drop [then]
    r> [if] fwd ! [else] drop [then]
    [if] fwd dup ! [then]
    over >r . +
    -if inv 1 . + then  [if] sq sqr [then]
    over >r >r
    @b [if] fwd dup >r [then] . + [if] fwd r> ! [then]
    -if inv 1 . + then  [if] sq sqr [then]  r> . +
    over >r >r
    @b [if] fwd dup >r [then] . + [if] fwd r> ! [then]
    -if inv 1 . + then  [if] sq sqr [then]  r> . +
    >r over over +  r> dup >r +
  [if] sq
    dup inv >r  j
    @b r> @b dup >r . +
    -if drop ! r> ! drop tail ; then
    drop drop ! ! r> tail ;
  [else]
    j . + dup
    [if] j @b [else] 0x20000 [then] dup >r +
  -until
  drop inv ! r> tail ;
  [then]
[if] sq
\ sqr ( d -- floor(d*d/2) ), A left on `succ`
: sqr  dup a!  2* 2* 2* 2* 2* 2* 2*  0 7 for +* unext  succ a!  >r drop r> ;
[then]

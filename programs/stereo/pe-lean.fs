\ pe-lean: the PE of pe.fs for the chain-winner mapping (`wta` 1), written so
\ that less of each pixel waits on the neighbours. Its inputs and outputs are
\ pe.fs's (the comment of pe.fs says what they are) but for the left pixels
\ between PEs, which go inverted; six things differ inside:
\   the winner goes on fast: the chain runs in lockstep (three rendezvous with
\     each neighbour a pixel), so the time from taking the running winner to
\     passing it on adds up along the 16 PEs into every pixel. ~SAD is made
\     before the winner comes, the disparity goes onto the return stack as it
\     arrives, and the value is compared and the pair written before anything
\     else: 8 opcodes from the value's arrival to the first write (as first
\     written; the packing of the later changes moves it by a few), against
\     13 to 15 in pe.fs (-12.9 % steps on the chain-winner SAD frame; with
\     the other five, -19.4 %);
\   the left phase keeps the new right column on the data stack (it arrives
\     with the bottom row on top, the order the rows are used in) and the row
\     costs on the return stack, A on `succ` and B on `lin` throughout, so a row
\     is `@b dup ! . +`, the cost, `>r` with no address to set (fewer opcodes, 3 %
\     less energy; alone it took 0.4 % more steps). A row's cost is |R - L|,
\     from x = R + ~L;
\   the left pixels go on inverted: P0 (`j` 0) inverts each as it comes from
\     the camera core and passes ~L on, and every other PE adds the ~L it takes
\     straight to R (no `inv` a row; -1.8 % more steps). The last PE passes
\     no pixels on, so nothing outside the chain sees them;
\   the SAD cost is inline in each row (no call and return; -1.9 % more
\     steps); SSD's, longer, stays a word of its own;
\   the window's two previous column sums live on the return stack (the
\     older under the newer), not in RAM, so A stays on `succ` from the left
\     phase to the winner's writes (-0.9 % more steps: as many opcodes a
\     pixel, 111.7 on pe3, but 6 more of them `.` and 6 fewer that work);
\   the rows' sum and the window are one run of adds, packed so that each
\     `+` follows a `.` or sits in slot 3 with the fewest `.`s (-3.0 % more).
\ With `j` 0 (P0) the winner starts from 0, 0x1FFFF, as in pe.fs. B stays on
\ `lin` for the winner, which on P1..P15 is `rin` (both the previous PE).
\ With `wta` 0 (min cores after the chain) it is pe.fs's delivery.
\ SAD and SSD (`sq`) both fit: 51 to 58 and 55 to 62 of 64 words.
needs rin
needs lin
needs succ
needs j
needs sq
needs fwd
needs wta
: main
  0 >r 0 >r
  begin
    rin b! @b @b @b  ' col a! @+ @+ @+
    [if] fwd succ b! !b !b !b [else] drop drop drop [then]
    ' col a!  dup !+  over !+  >r over !+ r>
    succ a!  lin b!
    @b [if] j [else] inv [then]  [if] fwd dup ! [then]  . + [if] sq cost [else] -if inv else 1 . + then [then] >r
    @b [if] j [else] inv [then]  [if] fwd dup ! [then]  . + [if] sq cost [else] -if inv else 1 . + then [then] >r
    @b [if] j [else] inv [then]  [if] fwd dup ! [then]  . + [if] sq cost [else] -if inv else 1 . + then [then]
    r> r> . + . +  r> r> over >r . + over >r . +
    [if] wta
      dup inv
      [if] j @b >r @b dup >r . + [else] 0 >r 0x1FFFF dup >r . + [then]
      -if drop r> r> ! ! drop else drop j ! ! r> r> drop drop then
    [else]
      succ a!  rin b!
      j if dup -1 . + for @b ! unext then drop
      !
    [then]
  again
[if] sq
: cost  1 . + -if inv 1 . + then  a >r  dup a! 0  17 for +* unext  drop drop a 2/  r> a! ;
[then]
: col 0 , 0 , 0 ,

\ pe-sad: the streaming PE of the chain-winner mapping for SAD alone
\ (`placement-wta-sad.json`, `placement-oa-sad.json`): what `pe-stream.fs`
\ with `sq` 0 computes, with the same protocol, feed and stacks (its header
\ says how), in fewer opcodes: 73.6 a pixel against 82.1, 43 of 64 words.
\ SAD only (`only sq 0`).
\ The second and third rows pass their left pixel on after the row's cost
\ rather than before it, in one word with the row's sum (`r> ! r> +`, the
\ `+` in slot 3 needs no `.`), and every row's difference is the `+` in
\ slot 3 of the word before its `-if`: 4 opcodes fewer in each of those two
\ rows and 1 in the first, the `.`s of pe-stream.fs's rows (in the PEs that
\ pass words on; the last, with `fwd` 0, is as pe-stream.fs's). The left pixel's
\ lag is then 6, or 10 when the row's difference is negative, against 6
\ always; each PE still waits about 19 steps a pixel, and the frame is 8 %
\ shorter than on pe-stream.fs (10,380,224 steps against 11,285,414, with
\ the same camera cores).
needs prev
needs succ
needs j
needs fwd
only sq 0
: main
  prev b!  succ a!
  0 >r 0 >r 0 >r 0 >r  0 0 0  tail ;
  begin
    drop r> !
: tail
    drop r>
    @b @b @b @b
    r> [if] fwd ! [else] drop [then]
    r> [if] fwd ! [else] drop [then]
    r> [if] fwd ! [else] drop [then]
    [if] fwd dup ! [then]
    over >r [if] fwd [else] . [then] +
    -if inv 1 . + then
    over >r >r
    @b [if] fwd dup >r [else] . [then] +
    -if inv 1 . + then  [if] fwd r> ! r> + [else] r> . + [then]
    over >r >r
    @b [if] fwd dup >r [else] . [then] +
    -if inv 1 . + then  [if] fwd r> ! r> + [else] r> . + [then]
    >r over over +  r> dup >r +
    j . + dup
    [if] j @b [else] 0x20000 [then] dup >r +
  -until
  drop inv ! r> tail ;

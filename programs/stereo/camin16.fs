\ camin16: camin.fs for the streaming chain (feed.fs before pe-stream.fs):
\ for SAD (`sq` 0) the three pixels it sends on `pe` are scaled by 16, the
\ oldest (row y-2) shifted out of the ring word by 5 and masked rather than
\ by 9 and shifted back; for SSD it sends them as camin.fs does. The ring
\ words are camin.fs's. The scaling here, not in the feed, takes 20 opcodes
\ a pixel out of the feed's fetch, which the first PE waits for: the
\ chain-winner frame -1.8 % steps.
\ With `unroll` 1 every shift is written out rather than a `for ... unext`
\ loop (no count to set, no `.`s of the loop's word): 24 and 20 opcodes a
\ pixel fewer for SAD (`rev` 0 and 1: 57 and 61 against 81), 23 and 19 for
\ SSD, in 2 words fewer to 1 more.
needs cam
needs head
needs tail
needs pe
needs rev
needs sq
needs unroll
: main
  begin
    cam b! @b  tail b! @b
  [if] rev
    over [if] sq [else] 2* 2* 2* 2* [then] pe b! !b
    dup 511 and dup [if] sq [else] 2* 2* 2* 2* [then] !b >r
  [else]
    dup 511 and >r
  [then]
    \ the oldest row, out of the ring word
    [if] unroll
      [if] sq 2/ 2/ 2/ 2/ 2/ 2/ 2/ 2/ 2/ [else] 2/ 2/ 2/ 2/ 2/ 0x3FFF0 and [then]
    [else]
      [if] sq 8 for 2/ unext [else] 4 for 2/ unext 0x3FFF0 and [then]
    [then]
  [if] rev
    !b r>
  [else]
    pe b! !b
    r> dup [if] sq [else] 2* 2* 2* 2* [then] !b
    over [if] sq [else] 2* 2* 2* 2* [then] !b
  [then]
    [if] unroll 2* 2* 2* 2* 2* 2* 2* 2* 2* . + [else] 8 for 2* unext  + [then]
    head b! !b
  again

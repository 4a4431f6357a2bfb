\ feed: the core before the first PE of pe-stream.fs. Each pixel it takes
\ the right column from `rin` (camin16.fs with `rev` 1: rows y, y-1, y-2)
\ and the left one from `lin` (`rev` 0: rows y-2, y-1, y), both scaled by
\ 16 there for SAD, negates the left pixels, and gives the first PE on `pe`
\ what a PE passes on: the right column bottom row last (s0 s1 s2 = rows
\ y-2, y-1, y), then the left pixels L0 L1 L2 (rows y, y-1, y-2).
\ The next pixel's columns are fetched as soon as the last left pixel is
\ taken, while the PEs sum their windows, with the right camera core's slow
\ third word (its `rev` 1 unpacking) last. At the end of a frame the feed
\ waits for a pixel that never comes, having given all it had. With `sq` 1
\ (SSD) it also gives the first PE its winner to beat: disparity 0 at
\ 0x1FFFF.
needs rin
needs lin
needs pe
needs sq
: main
  pe a!  fetch
  begin  ! ! ! !  inv 1 . + !  inv 1 . + !  [if] sq 0 ! 0x1FFFF ! [then]  fetch  again
\ fetch ( -- L2 L1 -L0 s2 s1 s0 )
: fetch
  rin b!  @b @b >r >r
  lin b!  @b @b @b  inv 1 . +
  r> r>
  rin b!  @b ;

\ feed: the core before the first PE of pe-stream.fs. Each pixel it takes
\ the right column from `rin` (a camera core with `rev` 1: rows y, y-1,
\ y-2) and the left one from `lin` (`rev` 0: rows y-2, y-1, y), scales the
\ pixels by 16 and negates the left ones, and gives the first PE on `pe`
\ what a PE passes on: the right column bottom row last (s0 s1 s2 = rows
\ y-2, y-1, y), then the left pixels L0 L1 L2 (rows y, y-1, y-2).
\ The next pixel's columns are fetched as soon as the last left pixel is
\ taken, while the PEs sum their windows, with the camera core's slow third
\ word (its `rev` 1 unpacking) last. The fetch takes about as long as the
\ first PE's window and winner (some 38 steps), so the feed is still on a
\ third of the frame's critical path. At the end of a frame the feed waits for a pixel that never comes,
\ having given all it had. With `sq` 1 (SSD) the pixels go unscaled and the
\ feed also gives the first PE its winner to beat: disparity 0 at 0x1FFFF.
needs rin
needs lin
needs pe
needs sq
: main
  pe a!  fetch
  begin  ! ! ! !  [if] sq [else] 2* 2* 2* 2* [then] inv 1 . + !  [if] sq [else] 2* 2* 2* 2* [then] inv 1 . + !  [if] sq 0 ! 0x1FFFF ! [then]  fetch  again
\ fetch ( -- L2 L1 -16L0 16s2 16s1 16s0 ), without the 16s for SSD (`sq` 1)
: fetch
  rin b!  @b @b >r >r
  lin b!  @b @b @b  [if] sq [else] 2* 2* 2* 2* [then] inv 1 . +
  r> [if] sq [else] 2* 2* 2* 2* [then]  r> [if] sq [else] 2* 2* 2* 2* [then]
  rin b!  @b [if] sq [else] 2* 2* 2* 2* [then] ;

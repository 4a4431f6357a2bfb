\ pack: the end of a chip's part of a PE chain that continues over SerDes
\ (`placement-deep64-pack.json`). Of the eight words `pe.fs` (`fwd` 1,
\ `wta` 1) passes on a pixel (the old right column top row first, the left
\ pixels bottom row first, the winner's disparity and SAD) it sends two to
\ `out`: the two pixels of the newest row (the right one 16 columns back, the
\ left one of this pixel), 256 x right + left, and the winner, 64 x SAD +
\ disparity. The next chip rebuilds the columns in its own row rings
\ (`unpack.fs`). SAD only (`only sq 0`): an SSD sum needs more than 12 bits.
needs in
needs out
only sq 0
: main
  in b!  out a!
  begin
    @b drop  @b drop  @b  2* 2* 2* 2* 2* 2* 2* 2*  @b xor !
    @b drop  @b drop
    @b @b  2* 2* 2* 2* 2* 2*  xor !
  again

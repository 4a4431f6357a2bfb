\ obavoid: "Ob Avoid". Adds up the white flags (0 or 1, from the `white`
\ core) of the depth stream from `in` in 12 vertical stripes, and after every
\ band of rows sends the 12 counts to `out` and starts again from zero: four
\ bands a frame give the 4x12 tiles, whose column sums are the stripe totals.
\ Stripe k (0..11) covers columns 31k .. 31k+46: neighbours overlap by 16.
\ A stream row of W words runs as segments of 16 and 15 columns, the
\ 16-column ones from the second on counting into two stripes, then the last
\ `tail` + 1 columns (372 .. W-1) into stripe 11. Stream word j of a row
\ counts as column j (the stream is one pixel ahead of the depth map's rows:
\ see the stereo reference).
\ Constants: rows (rows per band, less one); tail (W - 373).
needs in
needs out
needs rows
needs tail
: main
  begin
    in b!
    rows for
      ' cnt a!  15 px  14 px
      10 for  a 1 . + a!  15 px2  14 px  next
      tail px
    next
    ' cnt a!  11 for  @ out b! !b  0 !+  next
  again
\ Add the next n+1 flags into the stripe at A.
: px  for  @b @ . + !  next ;
\ The same into the stripes at A and A-1 (the overlap).
: px2  for  @b dup @ + !  a -1 + a!  @ . + !  a 1 + a!  next ;
: cnt
zeros 12

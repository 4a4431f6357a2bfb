\ ring: one segment of a row-delay ring. The segments from a camera core's
\ `head` round to its `tail` hold one image row of packed pixel pairs
\ (row y-1 in bits 0-8, row y-2 in bits 9-17). A segment first sends its
\ oldest word to `out`, then takes a new one from `in` in its place, so the
\ camera core gets the word of the same column one row back before it has to
\ give the new one. The buffer starts as zeros: the rows above the image.
\ Constants: len (buffer words, at most 55), rounds (len - 1).
needs in
needs out
needs len
needs rounds
zeros len
org 55
: main
  dup xor a!  rounds for  @ out b! !b  in b! @b !+  next
  main ;

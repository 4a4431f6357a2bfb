\ unpack: the start of a chip's part of a PE chain continued over SerDes
\ (`placement-deep64-pack.json`), the other end of `pack.fs`. A pixel's first
\ word from `in` gives the left camera core `lin` its pixel and the right one
\ `rin` theirs (the right view 16 columns later than the chip before saw it);
\ each sends back its column, which goes on to the first PE on `pe` with the
\ winner from the second word (disparity, then SAD): the eight words that PE
\ would have had from the last PE of the chip before, as `pe.fs` takes them
\ on one port. The camera cores' rings rebuild the rows above.
needs in
needs lin
needs rin
needs pe
: main
  pe a!
  begin
    in b! @b  dup 255 and  lin b! !b
    2/ 2/ 2/ 2/ 2/ 2/ 2/ 2/  rin b! !b
    @b ! @b ! @b !
    lin b! @b ! @b ! @b !
    in b! @b  dup 63 and !  2/ 2/ 2/ 2/ 2/ 2/  4095 and !
  again

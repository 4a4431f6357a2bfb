\ dout-key: the depth-map core of the chain of pe-stream.fs. For SAD (`sq`
\ 0) it takes the winner's one word (the complement of 16 x SAD +
\ disparity) and writes the disparity to the sink; for SSD (`sq` 1) it takes
\ the disparity and its SSD, as dout.fs does, and writes the disparity.
needs in
needs out
needs sq
: main
  in b! out a!
  begin [if] sq @b @b drop ! [else] @b inv 15 and ! [then] again

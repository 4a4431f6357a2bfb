\ dout-key: take the winner from the last PE of pe-stream.fs (the complement
\ of 16 x SAD + disparity) and write the disparity to the depth-map sink.
needs in
needs out
: main
  in b! out a!
  begin @b inv 15 and ! again

\ dout: take the disparity and its best value from the last min-search core
\ and write the disparity to the depth-map sink.
needs in
needs out
: main
  in b! out a!
  begin @b @b drop ! again

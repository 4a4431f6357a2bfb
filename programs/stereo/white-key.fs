\ white-key: white.fs for the chain of pe-stream.fs, whose winner is one word
\ (the complement of 16 x SAD + disparity): send 1 to `out` when the
\ disparity is at least `near`, else 0.
needs in
needs out
needs near
: main
  in b!  out a!
  begin  @b inv 15 and  inv near . +  -if drop 1 else drop 0 then  !  again

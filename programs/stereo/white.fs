\ white: take each pixel's winner (disparity, then its SAD value) from the
\ PE chain on `in`, and send 1 to `out` when the disparity is at least `near`
\ (a near, "white" pixel), else 0.
needs in
needs out
needs near
: main
  in b!  out a!
  begin  @b @b drop  inv near . +  -if drop 1 else drop 0 then  !  again

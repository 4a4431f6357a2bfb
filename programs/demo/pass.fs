\ pass: forward every word from `in` to `out`.
\ Ports: in, out.
: main
  in b!  out a!
  begin @b ! again

\ relay: forward every word from `in` to `out`, forever.
\ Used for pipeline stages that only pass data on, and by the mapper for the
\ relay cores it places on routes between roles that are not neighbours.
needs in
needs out
: main
  in b!  out a!
  begin @b ! again

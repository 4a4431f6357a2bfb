\ camin: a camera core (Rin or Lin). For each pixel p of row y from `cam`
\ it takes the packed pair (row y-1 | row y-2 << 9) of the same column from the
\ ring `tail`, sends the column to the PE chain on `pe`, top to bottom
\ (y-2, y-1, y), or bottom to top when `rev` is 1 (the left camera: the PEs
\ keep the right column bottom first and pair the left pixels in that order),
\ and puts the pair (row y | row y-1 << 9) into the ring `head`.
needs cam
needs head
needs tail
needs pe
needs rev
: main
  begin
    cam b! @b  tail b! @b      \ p e
  [if] rev
    over pe b! !b              \ p e          sent p
    dup 511 and dup !b >r      \ p e          sent a = row y-1
    8 for 2/ unext !b          \ p            sent b = row y-2
    r>
  [else]
    dup 511 and >r             \ p e          R: a = row y-1
    8 for 2/ unext             \ p b          b = row y-2
    pe b! !b                   \ p
    r> dup !b                  \ p a          sent b, a
    over !b                    \ p a          sent p
  [then]
    8 for 2* unext  +          \ p | a<<9
    head b! !b
  again

\ camin: a camera core (Rin or Lin). For each pixel p of row y from `cam`
\ it takes the packed pair (row y-1 | row y-2 << 9) of the same column from the
\ ring `tail`, sends the column top to bottom (y-2, y-1, y) to the PE chain on
\ `pe`, and puts the pair (row y | row y-1 << 9) into the ring `head`.
needs cam
needs head
needs tail
needs pe
: main
  begin
    cam b! @b  tail b! @b      \ p e
    dup 511 and >r             \ p e          R: a = row y-1
    8 for 2/ unext             \ p b          b = row y-2
    pe b! !b                   \ p
    r> dup !b                  \ p a          sent b, a
    8 for 2* unext             \ p a<<9
    over !b  +                 \ p | a<<9     sent p
    head b! !b
  again

// Seeded dealing: a dealer secret-shares a value among N parties but sends only the shares that
// cannot come from a key it already shares with the receiver.
//
// A degree-e polynomial is fixed by its values at any e + 1 points, and for a uniformly random
// polynomial (or one uniform given f(0) = s) the values at any e points other than the fixed
// ones are independent and uniform. So a dealer may draw the shares of e peers from a PRF keyed
// with the pairwise key it shares with each of them, take one more value (the anchor: the
// secret, or its own share when the secret is itself random), and derive every other point by
// Lagrange interpolation. The sharing has the distribution of an ordinary one (up to the PRF),
// and the e seeded peers need no message. Any t receivers see t pseudo-random values, each known
// to the dealer and to that receiver only. doc/protocols.md, "Pairwise keys and seeded
// sharings", has the argument.
//
// Dealer d's peers in cyclic order: peer k is (d + k) mod N, k = 1 .. N - 1. A degree-e sharing
// seeds peers k = 1 .. e and sends to peers k = e + 1 .. N - 1.
#pragma once

#include <vector>

#include "privauction/field.h"
#include "privauction/shamir.h"

namespace privauction {

struct SeededSharingMap {
  int dealer = 0;
  int degree = 0;
  // The anchor is f(0) (a given secret) when true, else f(x_dealer) (a private random share).
  bool anchor_is_secret = false;
  // weights[r][c]: derived value r from known value c. Known values, in order: the anchor, then
  // the seeded peers k = 1 .. e. Derived values, in order: the other of {f(0), f(x_dealer)},
  // then the sent peers k = e + 1 .. N - 1.
  std::vector<std::vector<Fp>> weights;
};

// Requires 0 <= degree <= N - 1.
SeededSharingMap MakeSeededSharingMap(const Shamir& shamir, int dealer, int degree,
                                      bool anchor_is_secret);

// derived must have room for 1 + (N - 1 - degree) values; seeded holds `degree` values.
void ApplySeededSharing(const Field& f, const SeededSharingMap& map, Fp anchor, const Fp* seeded,
                        Fp* derived);

// Party p's position k in dealer d's cyclic peer order (0 for the dealer itself).
inline int SeededPosition(int dealer, int party, int n) { return (party - dealer + n) % n; }
// Dealer d's peer at position k.
inline int SeededPeer(int dealer, int k, int n) { return (dealer + k) % n; }

}  // namespace privauction

// Random test inputs drawn from the library's own seeded streams (tests are deterministic).
#pragma once

#include "mrnav/core/rng.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav::test {

/// A vector with every coordinate uniform in [lo, hi).
template <unsigned DIM>
VectorDIM<double, DIM> random_vector(Rng& rng, double lo, double hi) {
  VectorDIM<double, DIM> v;
  for (unsigned k = 0; k < DIM; ++k) v[k] = rng.uniform(lo, hi);
  return v;
}

}  // namespace mrnav::test

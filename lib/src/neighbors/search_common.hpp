#pragma once
// Pieces shared by the neighbour searches: input checks, the distance test every search must
// apply identically, cell coordinates, and the parallel assembly of a NeighborList.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/error.hpp"
#include "surfrec/core/types.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

namespace surfrec::neighbors::detail {

/// The distance test of every search: |a − b|² computed in float in this exact order, so all
/// searches (and the brute-force oracle) agree bit for bit on borderline pairs.
inline float squared_distance(Vec3f a, Vec3f b) {
  const float dx = a.x - b.x;
  const float dy = a.y - b.y;
  const float dz = a.z - b.z;
  return dx * dx + dy * dy + dz * dz;
}

/// Grid cells are this much larger than the radius. A pair passing the float test
/// `|a − b|² < r²` has an exact per-axis separation below r·(1 + 1e-7); the margin guarantees that
/// such a pair lies in the same or adjacent cells despite rounding in the cell computation.
inline constexpr double cell_margin = 1.0 + 1e-5;

/// Cell coordinates must stay well inside int64 so that c ± 1 cannot overflow.
inline constexpr double max_cell_coordinate = 4.6e18;  // < 2^62

/// Checks the radius and the positions of a build(); returns 1 / cell size.
/// \param need_cells also check that every coordinate / cell size fits the cell coordinate range
inline double validate_build(std::span<const Vec3f> positions, float radius, const char* search_name, bool need_cells) {
  const std::string who = std::string(search_name) + " neighbour search: ";
  if (!(radius > 0.0f) || !std::isfinite(radius))
    throw InvalidInput(who + "the radius must be positive and finite, got " + std::to_string(radius));
  const float r2 = radius * radius;
  if (!(r2 > 0.0f) || !std::isfinite(r2))
    throw InvalidInput(who + "the radius " + std::to_string(radius) + " squared is not representable as a float");
  if (positions.size() > std::numeric_limits<std::uint32_t>::max())
    throw InvalidInput(who + "at most 2^32 − 1 particles are supported, got " + std::to_string(positions.size()));
  const double inverse_cell = 1.0 / (static_cast<double>(radius) * cell_margin);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3f p = positions[i];
    if (!is_finite(p)) throw InvalidInput(who + "particle " + std::to_string(i) + " has a non-finite position");
    if (need_cells) {
      const double m = std::max(
          {std::abs(static_cast<double>(p.x)), std::abs(static_cast<double>(p.y)), std::abs(static_cast<double>(p.z))});
      if (m * inverse_cell >= max_cell_coordinate)
        throw InvalidInput(who + "particle " + std::to_string(i) + " lies too far from the origin (" +
                           std::to_string(m) + ") for grid cells of size " + std::to_string(radius));
    }
  }
  return inverse_cell;
}

/// Integer cell coordinates of a point (floor of coordinate / cell size).
struct Cell {
  std::int64_t x = 0, y = 0, z = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

inline Cell cell_of(Vec3f p, double inverse_cell) {
  return {static_cast<std::int64_t>(std::floor(static_cast<double>(p.x) * inverse_cell)),
          static_cast<std::int64_t>(std::floor(static_cast<double>(p.y) * inverse_cell)),
          static_cast<std::int64_t>(std::floor(static_cast<double>(p.z) * inverse_cell))};
}

/// A good 64-bit mixer (the finaliser of splitmix64).
inline std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

inline std::uint64_t hash_cell(const Cell& c) {
  std::uint64_t h = mix64(static_cast<std::uint64_t>(c.x) + 0x9e3779b97f4a7c15ULL);
  h = mix64(h ^ static_cast<std::uint64_t>(c.y));
  return mix64(h ^ (static_cast<std::uint64_t>(c.z) + 0x632be59bd9b4e019ULL));
}

/// Stable LSD radix sort of (key, value) pairs with 11-bit digits; only as many passes as the
/// largest key needs.
inline void radix_sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values) {
  constexpr int digit_bits = 11;
  constexpr std::size_t buckets = std::size_t{1} << digit_bits;
  const std::size_t n = keys.size();
  if (n < 2) return;
  const std::uint64_t max_key = *std::max_element(keys.begin(), keys.end());
  const int bits = std::bit_width(max_key);
  std::vector<std::uint64_t> keys_tmp(n);
  std::vector<std::uint32_t> values_tmp(n);
  std::vector<std::size_t> count(buckets);
  for (int shift = 0; shift < bits; shift += digit_bits) {
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) ++count[(keys[i] >> shift) & (buckets - 1)];
    std::size_t sum = 0;
    for (auto& c : count) {
      const std::size_t k = c;
      c = sum;
      sum += k;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = count[(keys[i] >> shift) & (buckets - 1)]++;
      keys_tmp[at] = keys[i];
      values_tmp[at] = values[i];
    }
    keys.swap(keys_tmp);
    values.swap(values_tmp);
  }
}

inline void check_query_range(std::size_t first, std::size_t last, std::size_t size, const char* search_name) {
  if (first > last || last > size)
    throw InvalidInput(std::string(search_name) + " neighbour search: query range [" + std::to_string(first) + ", " +
                       std::to_string(last) + ") is not within the " + std::to_string(size) + " indexed particles");
}

/// A growable array of neighbour indices, written by the visitors of fill_neighbor_list. Besides
/// push_back it offers room for a whole candidate range, so that a scan can store every candidate
/// and advance by the result of the distance test, without a branch.
struct IndexBuffer {
  std::vector<std::uint32_t> data;
  std::size_t size = 0;

  void push_back(std::uint32_t v) {
    if (size == data.size()) grow(size + 1);
    data[size++] = v;
  }
  /// Room for `n` more entries; returns where they go. Commit with `size += used`.
  std::uint32_t* reserve_more(std::size_t n) {
    if (size + n > data.size()) grow(size + n);
    return data.data() + size;
  }
  void grow(std::size_t needed) { data.resize(std::max(needed, 2 * data.size() + 256)); }
};

/// Appends the indices of the candidates begin … end−1 (positions `pos`, indices `index`) that lie
/// strictly within `radius_squared` of `p`.
inline void scan_candidates(const Vec3f* pos, const std::uint32_t* index, std::uint32_t begin, std::uint32_t end,
                            Vec3f p, float radius_squared, IndexBuffer& buffer) {
  std::uint32_t* out = buffer.reserve_more(end - begin);
  std::size_t used = 0;
  for (std::uint32_t k = begin; k < end; ++k) {
    out[used] = index[k];
    used += squared_distance(pos[k], p) < radius_squared ? 1 : 0;
  }
  buffer.size += used;
}

/// scan_candidates() storing each candidate's own number k (its place in `pos`) instead of an index.
inline void scan_stored_candidates(const Vec3f* pos, std::uint32_t begin, std::uint32_t end, Vec3f p,
                                   float radius_squared, IndexBuffer& buffer) {
  std::uint32_t* out = buffer.reserve_more(end - begin);
  std::size_t used = 0;
  for (std::uint32_t k = begin; k < end; ++k) {
    out[used] = k;
    used += squared_distance(pos[k], p) < radius_squared ? 1 : 0;
  }
  buffer.size += used;
}

/// State a visitor may keep from one query to the next within a chunk (e.g. the last cell).
struct NoState {};

/// Fills `out` with the neighbours of queries first … last−1 in parallel.
///
/// `visit(i, buffer, state)` appends the neighbours of particle i to `buffer`, an IndexBuffer (a plain template
/// call, so the per-pair loop inside it is inlined); `state` is a `State` that lives for one chunk
/// of consecutive queries. Queries are processed in chunks with dynamic scheduling, each chunk
/// writing its own buffer; the buffers are then concatenated in query order.
/// `order`, if not empty, is a permutation of 0 … last−first−1 giving the order in which the
/// queries are processed (e.g. sorted by cell, for cache locality); the output is in query order
/// regardless.
template <class State = NoState, class Visit>
void fill_neighbor_list(std::size_t first, std::size_t last, NeighborList& out, std::span<const std::uint32_t> order,
                        const Visit& visit) {
  const std::size_t count = last - first;
  out.offsets.assign(count + 1, 0);
  out.indices.clear();
  if (count == 0) return;
  const bool reordered = !order.empty();

  constexpr std::size_t chunk_size = 512;
  const std::size_t chunks = (count + chunk_size - 1) / chunk_size;
  std::vector<IndexBuffer> buffers(chunks);
  // Reordered: where each query's neighbours start in its chunk's buffer (count in offsets[q+1]).
  std::vector<std::uint64_t> local_start(reordered ? count : 0);
  std::exception_ptr error;

#pragma omp parallel for schedule(dynamic, 1)
  for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(chunks); ++c) {
    try {
      auto& buffer = buffers[static_cast<std::size_t>(c)];
      State state{};
      const std::size_t begin = static_cast<std::size_t>(c) * chunk_size;
      const std::size_t end = std::min(count, begin + chunk_size);
      for (std::size_t k = begin; k < end; ++k) {
        if (reordered) {
          const std::size_t q = order[k];
          const std::size_t before = buffer.size;
          visit(first + q, buffer, state);
          local_start[q] = before;
          out.offsets[q + 1] = buffer.size - before;  // the count, for now
        } else {
          visit(first + k, buffer, state);
          out.offsets[k + 1] = buffer.size;  // relative to the chunk, for now
        }
      }
    } catch (...) {
#pragma omp critical(surfrec_neighbor_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);

  if (!reordered) {
    std::vector<std::uint64_t> base(chunks + 1, 0);
    for (std::size_t c = 0; c < chunks; ++c) base[c + 1] = base[c] + buffers[c].size;
    out.indices.resize(base[chunks]);
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t c = 0; c < static_cast<std::ptrdiff_t>(chunks); ++c) {
      const auto cc = static_cast<std::size_t>(c);
      const auto& data = buffers[cc].data;
      std::copy(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(buffers[cc].size),
                out.indices.begin() + static_cast<std::ptrdiff_t>(base[cc]));
      buffers[cc] = IndexBuffer{};
      const std::size_t begin = cc * chunk_size;
      const std::size_t end = std::min(count, begin + chunk_size);
      for (std::size_t q = begin; q < end; ++q) out.offsets[q + 1] += base[cc];
    }
    return;
  }

  // Reordered: counts → offsets, then gather every query's list from its chunk's buffer.
  std::vector<std::uint32_t> chunk_of(count);
  for (std::size_t k = 0; k < count; ++k) chunk_of[order[k]] = static_cast<std::uint32_t>(k / chunk_size);
  for (std::size_t q = 0; q < count; ++q) out.offsets[q + 1] += out.offsets[q];
  out.indices.resize(out.offsets[count]);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t sq = 0; sq < static_cast<std::ptrdiff_t>(count); ++sq) {
    const auto q = static_cast<std::size_t>(sq);
    const auto& data = buffers[chunk_of[q]].data;
    const auto from = data.begin() + static_cast<std::ptrdiff_t>(local_start[q]);
    std::copy(from, from + static_cast<std::ptrdiff_t>(out.offsets[q + 1] - out.offsets[q]),
              out.indices.begin() + static_cast<std::ptrdiff_t>(out.offsets[q]));
  }
}

}  // namespace surfrec::neighbors::detail

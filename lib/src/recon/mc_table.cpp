#include "mc_table.hpp"

#include <algorithm>
#include <stdexcept>

namespace surfrec::recon::detail {

namespace {

// Corners (x, y, z bits) of each face, counter-clockwise about the outward normal m: with
// in-plane axes u, v chosen so that e_u × e_v = m, the order is (0,0) (1,0) (1,1) (0,1) in (u, v).
constexpr int corner(int x, int y, int z) { return x | (y << 1) | (z << 2); }
const std::array<std::array<int, 4>, 6> kFaces = {{
    {corner(0, 0, 0), corner(0, 0, 1), corner(0, 1, 1), corner(0, 1, 0)},  // -x: u = z, v = y
    {corner(1, 0, 0), corner(1, 1, 0), corner(1, 1, 1), corner(1, 0, 1)},  // +x: u = y, v = z
    {corner(0, 0, 0), corner(1, 0, 0), corner(1, 0, 1), corner(0, 0, 1)},  // -y: u = x, v = z
    {corner(0, 1, 0), corner(0, 1, 1), corner(1, 1, 1), corner(1, 1, 0)},  // +y: u = z, v = x
    {corner(0, 0, 0), corner(0, 1, 0), corner(1, 1, 0), corner(1, 0, 0)},  // -z: u = y, v = x
    {corner(0, 0, 1), corner(1, 0, 1), corner(1, 1, 1), corner(0, 1, 1)},  // +z: u = x, v = y
}};

// The cube edge joining two corners that differ in one bit.
int edge_between(int a, int b) {
  const int diff = a ^ b;
  const int axis = diff == 1 ? 0 : (diff == 2 ? 1 : 2);
  const int origin = std::min(a, b);
  // Edges of one axis are numbered by the two other bits of their origin corner.
  int slot = 0, bit = 0;
  for (int k = 0; k < 3; ++k)
    if (k != axis) slot |= ((origin >> k) & 1) << bit++;
  return axis * 4 + slot;
}

// Faces (0–5) each cube edge lies on.
std::array<std::array<int, 2>, 12> edge_faces() {
  std::array<std::array<int, 2>, 12> out{};
  std::array<int, 12> n{};
  for (int f = 0; f < 6; ++f)
    for (int k = 0; k < 4; ++k) {
      const int e = edge_between(kFaces[f][k], kFaces[f][(k + 1) % 4]);
      out[e][n[e]++] = f;
    }
  return out;
}

bool share_face(int e1, int e2, const std::array<std::array<int, 2>, 12>& faces) {
  for (int a : faces[e1])
    for (int b : faces[e2])
      if (a == b) return true;
  return false;
}

// Triangulates a polygon (cube edges in order) so that no diagonal joins two edges of a common
// face; returns false if impossible. Prefers a fan, then searches all triangulations.
bool triangulate(const std::vector<int>& loop, const std::array<std::array<int, 2>, 12>& faces,
                 std::vector<std::uint8_t>& out, bool& used_fan) {
  const int n = static_cast<int>(loop.size());
  auto diagonal_ok = [&](int i, int j) {
    const int d = (j - i + n) % n;
    if (d == 1 || d == n - 1) return true;  // polygon side, not a diagonal
    return !share_face(loop[i], loop[j], faces);
  };
  for (int s = 0; s < n; ++s) {
    bool ok = true;
    for (int k = 2; k < n - 1 && ok; ++k) ok = diagonal_ok(s, (s + k) % n);
    if (!ok) continue;
    for (int k = 1; k + 1 < n; ++k) {
      out.push_back(static_cast<std::uint8_t>(loop[s]));
      out.push_back(static_cast<std::uint8_t>(loop[(s + k) % n]));
      out.push_back(static_cast<std::uint8_t>(loop[(s + k + 1) % n]));
    }
    used_fan = true;
    return true;
  }
  used_fan = false;
  // General search by dynamic programming over sub-polygons i..j (an O(n³) table): feasible[i][j]
  // says whether polygon vertices i..j, closed by the edge (i, j), can be triangulated.
  std::vector<std::vector<int>> apex(n, std::vector<int>(n, -1));
  std::vector<std::vector<char>> feasible(n, std::vector<char>(n, 0));
  for (int i = 0; i + 1 < n; ++i) feasible[i][i + 1] = 1;
  for (int length = 2; length < n; ++length)
    for (int i = 0; i + length < n; ++i) {
      const int j = i + length;
      for (int k = i + 1; k < j && !feasible[i][j]; ++k)
        if (diagonal_ok(i, k) && diagonal_ok(k, j) && feasible[i][k] && feasible[k][j]) feasible[i][j] = 1, apex[i][j] = k;
    }
  if (!feasible[0][n - 1]) return false;
  std::vector<std::uint8_t> acc;
  std::vector<std::pair<int, int>> pending{{0, n - 1}};
  while (!pending.empty()) {
    const auto [i, j] = pending.back();
    pending.pop_back();
    if (j - i < 2) continue;
    const int k = apex[i][j];
    acc.push_back(static_cast<std::uint8_t>(loop[i]));
    acc.push_back(static_cast<std::uint8_t>(loop[k]));
    acc.push_back(static_cast<std::uint8_t>(loop[j]));
    pending.push_back({i, k});
    pending.push_back({k, j});
  }
  out.insert(out.end(), acc.begin(), acc.end());
  return true;
}

}  // namespace

int mc_edge_origin(int e) {
  const int axis = e / 4, slot = e % 4;
  int origin = 0, bit = 0;
  for (int k = 0; k < 3; ++k)
    if (k != axis) origin |= ((slot >> bit++) & 1) << k;
  return origin;
}

const std::array<std::array<int, 4>, 6>& mc_faces() { return kFaces; }

bool mc_face_is_ambiguous(int case_bits, int face) {
  const auto& f = kFaces[face];
  const bool a = (case_bits >> f[0]) & 1, b = (case_bits >> f[1]) & 1, c = (case_bits >> f[2]) & 1,
             d = (case_bits >> f[3]) & 1;
  return a == c && b == d && a != b;
}

const McTable& McTable::instance(bool with_face_choices) {
  if (with_face_choices) {
    static const McTable full(1 << 14);
    return full;
  }
  static const McTable plain(1 << 8);
  return plain;
}

McTable::McTable(int configurations) {
  const auto faces = edge_faces();
  offsets_.reserve(static_cast<std::size_t>(configurations) + 1);
  offsets_.push_back(0);
  for (int index = 0; index < configurations; ++index) {
    const int bits = index & 0xff, choice = index >> 8;
    // next[e] = the edge that follows cube edge e in its loop (-1: e does not cross).
    std::array<int, 12> next;
    next.fill(-1);
    for (int f = 0; f < 6; ++f) {
      const auto& q = kFaces[f];
      int entries[2], exits[2], n_entry = 0, n_exit = 0, entry_pos[2] = {0, 0}, exit_pos[2] = {0, 0};
      for (int k = 0; k < 4; ++k) {
        const bool in0 = (bits >> q[k]) & 1, in1 = (bits >> q[(k + 1) % 4]) & 1;
        if (in0 == in1) continue;
        const int e = edge_between(q[k], q[(k + 1) % 4]);
        if (!in0) entry_pos[n_entry] = k, entries[n_entry++] = e;
        else exit_pos[n_exit] = k, exits[n_exit++] = e;
      }
      const bool join_inside = ((choice >> f) & 1) != 0;
      for (int a = 0; a < n_entry; ++a) {
        // Pair the entry with the next exit counter-clockwise (inside corners kept apart), or,
        // on an ambiguous face with join_inside, with the previous one.
        int best = -1, best_distance = 5;
        for (int b = 0; b < n_exit; ++b) {
          int distance = (exit_pos[b] - entry_pos[a] + 4) % 4;
          if (join_inside && n_entry == 2) distance = (entry_pos[a] - exit_pos[b] + 4) % 4;
          if (distance < best_distance) best_distance = distance, best = b;
        }
        next[entries[a]] = exits[best];
      }
    }
    std::array<bool, 12> done{};
    bool all_fan = true;
    int loops_in_cell = 0;
    for (int start = 0; start < 12; ++start) {
      if (next[start] < 0 || done[start]) continue;
      std::vector<int> loop;
      for (int e = start; !done[e]; e = next[e]) {
        done[e] = true;
        loop.push_back(e);
        if (next[e] < 0) throw std::logic_error("marching cubes table: open loop");
      }
      bool fan = true;
      if (!triangulate(loop, faces, edges_, fan)) {
        // Every triangulation would need a diagonal that the neighbouring cell might repeat:
        // fan around an extra vertex at the loop's centre instead (code kCentreCode + loop number).
        const auto centre = static_cast<std::uint8_t>(kCentreCode + loops_in_cell);
        for (std::size_t k = 0; k < loop.size(); ++k) {
          edges_.push_back(centre);
          edges_.push_back(static_cast<std::uint8_t>(loop[k]));
          edges_.push_back(static_cast<std::uint8_t>(loop[(k + 1) % loop.size()]));
        }
        ++centre_loops_;
      }
      ++loops_in_cell;
      all_fan = all_fan && fan;
    }
    if (!all_fan) ++non_fan_cases_;
    offsets_.push_back(static_cast<std::uint32_t>(edges_.size()));
  }
}

}  // namespace surfrec::recon::detail

// Our generated Marching Cubes table against VTK's vtkMarchingCubes, case by case: the same
// polygons (the crossing edges of a cell joined into the same loops) in all 256 cases; how many
// cases are also split into the same triangles is reported (the diagonals are our own choice).
#include <doctest/doctest.h>

#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkMarchingCubes.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "recon/mc_table.hpp"

namespace {

using Triangle = std::array<int, 3>;  // cube edges, sorted
using Polygon = std::set<int>;

// Our edge numbering (mc_table.hpp) of the edge whose midpoint is p (coordinates 0, 0.5 or 1).
int edge_at(const double (&p)[3]) {
  int axis = -1, slot = 0, bit = 0;
  for (int k = 0; k < 3; ++k) {
    const long twice = std::lround(p[k] * 2);
    if (twice == 1) axis = k;
  }
  REQUIRE(axis >= 0);
  for (int k = 0; k < 3; ++k)
    if (k != axis) slot |= static_cast<int>(std::lround(p[k])) << bit++;
  return axis * 4 + slot;
}

std::vector<Triangle> vtk_triangles(int case_bits) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(2, 2, 2);
  vtkNew<vtkFloatArray> values;
  values->SetNumberOfTuples(8);
  for (int c = 0; c < 8; ++c) values->SetValue(c, (case_bits >> c) & 1 ? 1.0f : 0.0f);  // point id = x + 2y + 4z
  image->GetPointData()->SetScalars(values);
  vtkNew<vtkMarchingCubes> mc;
  mc->SetInputData(image);
  mc->SetValue(0, 0.5);
  mc->ComputeNormalsOff();
  mc->ComputeGradientsOff();
  mc->ComputeScalarsOff();
  mc->Update();
  vtkPolyData* out = mc->GetOutput();
  std::vector<Triangle> triangles;
  vtkNew<vtkIdList> ids;
  vtkCellArray* polys = out->GetPolys();
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    REQUIRE(ids->GetNumberOfIds() == 3);
    Triangle t{};
    for (int k = 0; k < 3; ++k) {
      double p[3];
      out->GetPoint(ids->GetId(k), p);
      t[static_cast<std::size_t>(k)] = edge_at(p);
    }
    std::sort(t.begin(), t.end());
    triangles.push_back(t);
  }
  std::sort(triangles.begin(), triangles.end());
  return triangles;
}

// Triangles joined where they share two vertices (a diagonal), as sets of cube edges.
std::set<Polygon> polygons(const std::vector<Triangle>& triangles) {
  std::vector<int> group(triangles.size());
  for (std::size_t i = 0; i < group.size(); ++i) group[i] = static_cast<int>(i);
  auto root = [&](int i) {
    while (group[static_cast<std::size_t>(i)] != i) i = group[static_cast<std::size_t>(i)];
    return i;
  };
  for (std::size_t a = 0; a < triangles.size(); ++a)
    for (std::size_t b = a + 1; b < triangles.size(); ++b) {
      int shared = 0;
      for (int x : triangles[a]) shared += std::count(triangles[b].begin(), triangles[b].end(), x) > 0 ? 1 : 0;
      if (shared == 2) group[static_cast<std::size_t>(root(static_cast<int>(b)))] = root(static_cast<int>(a));
    }
  std::vector<Polygon> by_root(triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i)
    by_root[static_cast<std::size_t>(root(static_cast<int>(i)))].insert(triangles[i].begin(), triangles[i].end());
  std::set<Polygon> out;
  for (auto& p : by_root)
    if (!p.empty()) out.insert(p);
  return out;
}

}  // namespace

TEST_CASE("the generated Marching Cubes table has VTK's polygons in all 256 cases") {
  const auto& table = surfrec::recon::detail::McTable::instance(false);
  int same_polygons = 0, same_triangles = 0;
  for (int c = 0; c < 256; ++c) {
    CAPTURE(c);
    std::vector<Triangle> ours;
    for (const std::uint8_t* e = table.begin(c); e != table.end(c); e += 3) {
      Triangle t{e[0], e[1], e[2]};
      std::sort(t.begin(), t.end());
      ours.push_back(t);
    }
    std::sort(ours.begin(), ours.end());
    const auto theirs = vtk_triangles(c);
    CHECK(ours.size() == theirs.size());
    const bool polygons_equal = polygons(ours) == polygons(theirs);
    CHECK(polygons_equal);
    same_polygons += polygons_equal ? 1 : 0;
    same_triangles += ours == theirs ? 1 : 0;
  }
  MESSAGE("256 cases: " << same_polygons << " with the same polygons, " << same_triangles
                        << " also split into the same triangles");
  CHECK(same_polygons == 256);
}

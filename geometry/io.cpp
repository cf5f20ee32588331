#include "geometry/io.h"

#include "geometry/geometry.h"

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <queue>
#include <set>
#include <sstream>
#include <unordered_map>

namespace tv {

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw WriteError(path + ": cannot open for writing");
    f.write(content.data(), static_cast<std::streamsize>(content.size()));
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw WriteError(path + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw WriteError(path + ": cannot rename the temporary file into place: " + ec.message());
  }
}

namespace {

std::uint64_t ekey(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

double loop_signed_volume(const std::vector<Vec3>& P, const std::vector<std::vector<int>>& faces) {
  double v = 0;
  for (const auto& l : faces) {
    const int n = static_cast<int>(l.size());
    const Vec3 c = length_weighted_centre(n, [&](int k) { return P[l[k]]; });
    for (int k = 0; k < n; ++k) v += c.dot(P[l[k]].cross(P[l[(k + 1) % n]])) / 6.0;
  }
  return v;
}

}  // namespace

void orient_cells_outward(PolyTissue& t, const std::string& source) {
  for (std::size_t j = 0; j < t.cells.size(); ++j) {
    auto& faces = t.cells[j];
    const std::string who = source + ": cell " + std::to_string(j);
    {
      std::set<std::vector<int>> seen;
      for (const auto& l : faces) {
        std::vector<int> key = l;
        std::sort(key.begin(), key.end());
        if (!seen.insert(key).second) throw InvalidInput(who + " lists the same face twice (duplicate face)");
      }
    }
    // undirected edge -> (face, direction) incidences
    std::unordered_map<std::uint64_t, std::vector<std::pair<int, bool>>> inc;
    for (std::size_t k = 0; k < faces.size(); ++k) {
      const auto& l = faces[k];
      for (std::size_t i = 0; i < l.size(); ++i) {
        const int a = l[i], b = l[(i + 1) % l.size()];
        inc[ekey(std::min(a, b), std::max(a, b))].emplace_back(static_cast<int>(k), a < b);
      }
    }
    for (const auto& [key, list] : inc) {
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      if (list.size() == 1)
        throw InvalidInput(who + " is not closed: edge " + std::to_string(a) + "-" + std::to_string(b) +
                           " belongs to only one of its faces");
      if (list.size() > 2)
        throw InvalidInput(who + " has a non-manifold edge " + std::to_string(a) + "-" + std::to_string(b) +
                           " shared by " + std::to_string(list.size()) + " of its faces");
    }
    std::vector<int> flip(faces.size(), -1);  // -1 unvisited, 0 keep, 1 reverse
    flip[0] = 0;
    std::queue<int> q;
    q.push(0);
    while (!q.empty()) {
      const int k = q.front();
      q.pop();
      const auto& l = faces[k];
      for (std::size_t i = 0; i < l.size(); ++i) {
        const int a = l[i], b = l[(i + 1) % l.size()];
        const bool dir_k = (a < b) != (flip[k] == 1);
        for (auto [o, dir] : inc[ekey(std::min(a, b), std::max(a, b))]) {
          if (o == k) continue;
          const int want = (dir == dir_k) ? 1 : 0;  // neighbours must run the edge the other way
          if (flip[o] < 0) {
            flip[o] = want;
            q.push(o);
          } else if (flip[o] != want) {
            throw InvalidInput(who + " cannot be oriented (its faces form a non-orientable surface)");
          }
        }
      }
    }
    for (std::size_t k = 0; k < faces.size(); ++k) {
      if (flip[k] < 0) throw InvalidInput(who + " is not connected: its faces form more than one surface");
      if (flip[k] == 1) std::reverse(faces[k].begin(), faces[k].end());
    }
    const double v = loop_signed_volume(t.points, faces);
    if (v < 0)
      for (auto& l : faces) std::reverse(l.begin(), l.end());
  }
}

PolyTissue import_tissue(const std::string& path, const ImportOptions& opt) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ReadError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw ReadError(path + ": is a directory, not a tissue file");
  if (fs::file_size(path, ec) == 0) throw ReadError(path + ": the file is empty");
  {
    std::ifstream f(path);
    if (!f) throw ReadError(path + ": cannot open for reading");
  }
  Assimp::Importer imp;
  // No post-processing: keep polygons as they are (no triangulation), weld ourselves.
  const aiScene* sc = imp.ReadFile(path, 0);
  if (!sc) throw ReadError(path + ": not a mesh file assimp can read (" + imp.GetErrorString() + ")");
  if (sc->mNumMeshes == 0) throw ReadError(path + ": not a tissue file: no meshes or groups found in it");

  PolyTissue t;
  std::vector<Vec3> raw;
  std::vector<std::vector<std::vector<int>>> raw_cells;
  std::vector<std::string> names;
  Eigen::AlignedBox3d box;
  for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) {
    const aiMesh* m = sc->mMeshes[mi];
    if (m->mNumFaces == 0) continue;
    const int base = static_cast<int>(raw.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const Vec3 p(m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z);
      if (!p.allFinite())
        throw InvalidInput(path + ": vertex " + std::to_string(v) + " of cell " + std::to_string(raw_cells.size()) +
                           " ('" + m->mName.C_Str() + "') has a non-finite coordinate");
      raw.push_back(p);
      box.extend(p);
    }
    std::vector<std::vector<int>> faces;
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      std::vector<int> l;
      for (unsigned k = 0; k < m->mFaces[f].mNumIndices; ++k) {
        if (m->mFaces[f].mIndices[k] >= m->mNumVertices)  // not every assimp loader checks
          throw InvalidInput(path + ": cell " + std::to_string(raw_cells.size()) + " face " +
                             std::to_string(f) + " uses vertex " + std::to_string(m->mFaces[f].mIndices[k]) +
                             " of " + std::to_string(m->mNumVertices));
        l.push_back(base + static_cast<int>(m->mFaces[f].mIndices[k]));
      }
      faces.push_back(std::move(l));
    }
    raw_cells.push_back(std::move(faces));
    names.emplace_back(m->mName.C_Str());
  }
  if (raw_cells.empty()) throw InvalidInput(path + ": the file contains no cells (no faces)");
  // weld by position on a hash grid
  if (!(box.diagonal().norm() < 1e300))
    throw InvalidInput(path + ": the vertex coordinates span more than 1e300 (a corrupted file?)");
  const double tol = opt.weld_tolerance * std::max(box.diagonal().norm(), 1e-300);
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  // grid coordinates from the box corner: at most diagonal / tol = 1 / weld_tolerance, so the
  // casts cannot overflow (p / tol could, for a tiny box far from the origin)
  const Vec3 corner = box.min();
  auto cell_of = [&](const Vec3& p, int dx, int dy, int dz) {
    const auto ix = static_cast<std::int64_t>(std::floor((p.x() - corner.x()) / tol)) + dx;
    const auto iy = static_cast<std::int64_t>(std::floor((p.y() - corner.y()) / tol)) + dy;
    const auto iz = static_cast<std::int64_t>(std::floor((p.z() - corner.z()) / tol)) + dz;
    return static_cast<std::uint64_t>(ix * 73856093) ^ static_cast<std::uint64_t>(iy * 19349663) ^
           static_cast<std::uint64_t>(iz * 83492791);
  };
  std::vector<int> weld(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find(cell_of(raw[i], dx, dy, dz));
          if (it == grid.end()) continue;
          for (int w : it->second)
            if ((t.points[w] - raw[i]).norm() <= tol) {
              found = w;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<int>(t.points.size());
      t.points.push_back(raw[i]);
      grid[cell_of(raw[i], 0, 0, 0)].push_back(found);
    }
    weld[i] = found;
  }
  for (std::size_t j = 0; j < raw_cells.size(); ++j) {
    std::vector<std::vector<int>> faces;
    for (std::size_t k = 0; k < raw_cells[j].size(); ++k) {
      std::vector<int> l;
      for (int r : raw_cells[j][k]) {
        const int w = weld[r];
        if (l.empty() || l.back() != w) l.push_back(w);
      }
      if (l.size() > 1 && l.front() == l.back()) l.pop_back();
      std::vector<int> s = l;
      std::sort(s.begin(), s.end());
      if (l.size() < 3 || std::adjacent_find(s.begin(), s.end()) != s.end())
        throw InvalidInput(path + ": cell " + std::to_string(j) + " ('" + names[j] + "') face " + std::to_string(k) +
                           " is degenerate (fewer than 3 distinct vertices after welding)");
      faces.push_back(std::move(l));
    }
    if (faces.size() < 4)
      throw InvalidInput(path + ": cell " + std::to_string(j) + " ('" + names[j] + "') has " +
                         std::to_string(faces.size()) + " faces; a closed polyhedron needs at least 4");
    t.cells.push_back(std::move(faces));
  }
  orient_cells_outward(t, path);
  return t;
}

void export_obj(const std::string& path, const Compiled& c, const Positions& X,
                const std::vector<std::int64_t>* ids) {
  std::ostringstream s;
  s.precision(17);
  s << "# turingvertex tissue: one object per cell, outward polygon faces\n";
  s << "# cells " << c.num_cells << " faces " << c.num_faces << " vertices " << X.cols() << "\n";
  for (int v = 0; v < X.cols(); ++v) s << "v " << X(0, v) << " " << X(1, v) << " " << X(2, v) << "\n";
  for (int j = 0; j < c.num_cells; ++j) {
    s << "o cell_" << (ids ? (*ids)[j] : j) << "\n";
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      s << "f";
      const int b = c.face_ptr[f], e = c.face_ptr[f + 1];
      if (c.cell_face_sign[p] > 0)
        for (int q = b; q < e; ++q) s << " " << c.face_vtx[q] + 1;
      else
        for (int q = e - 1; q >= b; --q) s << " " << c.face_vtx[q] + 1;
      s << "\n";
    }
  }
  write_file_atomic(path, s.str());
}

void export_vtu(const std::string& path, const Compiled& c, const Positions& X, const CellFields& fields) {
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?>\n"
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
       "<UnstructuredGrid>\n<Piece NumberOfPoints=\""
    << X.cols() << "\" NumberOfCells=\"" << c.num_cells << "\">\n";
  s << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (int v = 0; v < X.cols(); ++v) s << X(0, v) << " " << X(1, v) << " " << X(2, v) << "\n";
  s << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (int v : c.cellv_idx) s << v << " ";
  s << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (int j = 0; j < c.num_cells; ++j) s << c.cellv_ptr[j + 1] << " ";
  s << "\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (int j = 0; j < c.num_cells; ++j) s << "42 ";
  s << "\n</DataArray>\n<DataArray type=\"Int64\" Name=\"faces\" format=\"ascii\">\n";
  std::vector<long> faceoffsets;
  long count = 0;
  for (int j = 0; j < c.num_cells; ++j) {
    s << c.cell_face_count(j);
    ++count;
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      const int b = c.face_ptr[f], e = c.face_ptr[f + 1];
      s << " " << (e - b);
      if (c.cell_face_sign[p] > 0)
        for (int q = b; q < e; ++q) s << " " << c.face_vtx[q];
      else
        for (int q = e - 1; q >= b; --q) s << " " << c.face_vtx[q];
      count += 1 + (e - b);
    }
    s << "\n";
    faceoffsets.push_back(count);
  }
  s << "</DataArray>\n<DataArray type=\"Int64\" Name=\"faceoffsets\" format=\"ascii\">\n";
  for (long o : faceoffsets) s << o << " ";
  s << "\n</DataArray>\n</Cells>\n<CellData>\n";
  for (const auto& [name, vals] : fields) {
    s << "<DataArray type=\"Float64\" Name=\"" << name << "\" format=\"ascii\">\n";
    for (double v : vals) s << v << " ";
    s << "\n</DataArray>\n";
  }
  s << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  write_file_atomic(path, s.str());
}

}  // namespace tv

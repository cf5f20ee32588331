#include "geometry/io.h"

#include "geometry/edge_key.h"
#include "geometry/geometry.h"

#include <Eigen/Geometry>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcntl.h>
#include <unistd.h>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <type_traits>
#include <charconv>
#include <cctype>
#include <string_view>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <queue>
#include <set>
#include <sstream>
#include <unordered_map>

namespace tv {

// Temporary file in the same folder (never the final name), fsync, rename onto the final name,
// fsync of the folder: a crash at any moment leaves the old file or the new one, complete.
void write_file_atomic(const std::string& path, const std::string& content, const std::string& what) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  auto fail = [&](const std::string& step) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw WriteError(path + ": cannot write " + what + " (" + step + ": " + err + ")");
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("open " + tmp);
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      ::close(fd);
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("fsync");
  }
  if (::close(fd) != 0) fail("close");
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("rename onto the final name");
  std::string folder = std::filesystem::path(path).parent_path().string();
  if (folder.empty()) folder = ".";
  const int dfd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {  // the rename itself durable; best effort (some file systems refuse)
    ::fsync(dfd);
    ::close(dfd);
  }
}

void orient_cells_outward(PolyTissue& t, const std::string& source) {
  // The positions once: a Map passed to loops_volume's `const Positions&` is copied into a
  // temporary matrix at every call, i.e. O(points) per cell (quadratic imports: 100 000 cells
  // took 61 s, 43 % of a 20 000-cell `check` in this function).
  Positions X(3, static_cast<Eigen::Index>(t.points.size()));
  for (std::size_t v = 0; v < t.points.size(); ++v) X.col(static_cast<Eigen::Index>(v)) = t.points[v];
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
        inc[undirected_edge_key(a, b)].emplace_back(static_cast<int>(k), a < b);
      }
    }
    for (const auto& [key, list] : inc) {
      const auto [a, b] = edge_key_ends(key);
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
        for (auto [o, dir] : inc[undirected_edge_key(a, b)]) {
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
    double v;
    Vec3 centroid;
    loops_volume(faces, X, v, centroid);
    if (v < 0)
      for (auto& l : faces) std::reverse(l.begin(), l.end());
  }
}

namespace {

// Cells as read, before welding: raw points and, per cell, its faces over raw point ids.
struct RawMesh {
  std::vector<Vec3> pts;
  std::vector<std::vector<std::vector<int>>> cells;
  std::vector<std::string> names;
  std::string grouping;  // how cells were told apart, for messages ("object", "group", "mesh", "node")
};

std::string read_whole(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ReadError(path + ": cannot open for reading");
  std::string buf;
  f.seekg(0, std::ios::end);
  buf.resize(static_cast<std::size_t>(f.tellg()));
  f.seekg(0, std::ios::beg);
  f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
  if (!f) throw ReadError(path + ": read failed");
  return buf;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// The OBJ reader's state: the file's text, the position in it, and the faces read so far with
// the object and group each belongs to (read_obj).
struct ObjParser {
  const std::string& path;
  const std::string& buf;
  RawMesh m;
  std::vector<int> fv;               // face vertices, flat
  std::vector<std::size_t> fptr{0};  // face ranges in fv
  std::vector<int> fobj, fgrp;       // object / group id of each face (-1: none yet)
  std::vector<std::size_t> fline;    // line of each face
  std::unordered_map<std::string, int> obj_id, grp_id;
  std::vector<std::string> obj_name, grp_name;
  int cur_obj = -1, cur_grp = -1;
  std::size_t pos = 0, line = 0;
  std::string joined;

  ObjParser(const std::string& file, const std::string& text) : path(file), buf(text) {}
  ReadError err(std::size_t ln, const std::string& what) const {
    return ReadError(path + ":" + std::to_string(ln) + ": " + what);
  }
  void next_line(std::string_view& out) {
    std::size_t end = buf.find('\n', pos);
    if (end == std::string::npos) end = buf.size();
    out = std::string_view(buf.data() + pos, end - pos);
    pos = end + 1;
    ++line;
    while (!out.empty() && (out.back() == '\r' || is_space(out.back()))) out.remove_suffix(1);
  }
  static int intern(std::unordered_map<std::string, int>& ids, std::vector<std::string>& names,
                    std::string_view n) {
    auto [it, fresh] = ids.emplace(std::string(n), static_cast<int>(names.size()));
    if (fresh) names.emplace_back(n);
    return it->second;
  }
  // L with the lines it continues (a trailing backslash) appended, in `joined`.
  std::string_view continued(std::string_view L) {
    if (L.empty() || L.back() != '\\') return L;
    joined.assign(L.substr(0, L.size() - 1));
    while (pos < buf.size()) {
      std::string_view M;
      next_line(M);
      const bool more = !M.empty() && M.back() == '\\';
      joined.push_back(' ');
      joined.append(M.substr(0, M.size() - (more ? 1 : 0)));
      if (!more) break;
    }
    return joined;
  }
  void vertex(std::string_view rest, std::size_t ln) {
    double c[3];
    const char* p = rest.data();
    const char* e = rest.data() + rest.size();
    for (int i = 0; i < 3; ++i) {
      while (p < e && is_space(*p)) ++p;
      if (p < e && *p == '+') ++p;
      const auto r = std::from_chars(p, e, c[i]);
      if (r.ec != std::errc() || (r.ptr < e && !is_space(*r.ptr)))
        throw err(ln, "vertex needs three numbers, got '" + std::string(rest) + "'");
      p = r.ptr;
    }
    m.pts.emplace_back(c[0], c[1], c[2]);
  }
  void face(std::string_view rest, std::size_t ln) {
    const char* p = rest.data();
    const char* e = rest.data() + rest.size();
    const std::size_t first = fv.size();
    while (p < e) {
      while (p < e && is_space(*p)) ++p;
      if (p == e) break;
      long idx = 0;
      const auto r = std::from_chars(p, e, idx);
      if (r.ec != std::errc()) throw err(ln, "face has a bad vertex index near '" + std::string(p, e) + "'");
      p = r.ptr;
      while (p < e && !is_space(*p)) {  // skip /t, //n, /t/n
        if (*p != '/' && !(*p >= '0' && *p <= '9') && *p != '-')
          throw err(ln, "face has a bad vertex index near '" + std::string(p, e) + "'");
        ++p;
      }
      const long nv = static_cast<long>(m.pts.size());
      if (idx == 0) throw err(ln, "face uses vertex index 0 (OBJ indices start at 1)");
      const long v = idx > 0 ? idx - 1 : nv + idx;
      if (v < 0 || v >= nv)
        throw err(ln, "face uses vertex " + std::to_string(idx) + " but only " + std::to_string(nv) +
                          " vertices are defined before it");
      fv.push_back(static_cast<int>(v));
    }
    if (fv.size() - first < 3) throw err(ln, "face has fewer than 3 vertices");
    fptr.push_back(fv.size());
    fobj.push_back(cur_obj);
    fgrp.push_back(cur_grp);
    fline.push_back(ln);
  }
  // One statement (comment stripped, trimmed, not empty).
  void statement(std::string_view L, std::size_t ln) {
    std::size_t k = 0;
    while (k < L.size() && !is_space(L[k])) ++k;
    const std::string_view kw = L.substr(0, k);
    std::string_view rest = trim(L.substr(k));
    if (kw == "v") {
      vertex(rest, ln);
    } else if (kw == "f") {
      face(rest, ln);
    } else if (kw == "o") {
      cur_obj = intern(obj_id, obj_name, rest);
    } else if (kw == "g") {
      cur_grp = intern(grp_id, grp_name, rest.empty() ? std::string_view("default") : rest);
    } else if (kw == "vp" || kw == "cstype" || kw == "curv" || kw == "curv2" || kw == "surf" || kw == "deg") {
      throw err(ln, "free-form geometry ('" + std::string(kw) + "') is not supported: export polygons");
    } else if (std::any_of(kw.begin(), kw.end(),
                           [](char c) { return static_cast<unsigned char>(c) < 32 || c == 127; })) {
      throw err(ln, "not an OBJ text file (binary data)");
    }
    // vt, vn, s, usemtl, mtllib, l, p and unknown keywords carry nothing a tissue needs
  }
  // The cells: one per object (o) when the file names objects, else one per group (g).
  RawMesh cells() {
    const bool by_object = !obj_name.empty();
    const std::vector<int>& key = by_object ? fobj : fgrp;
    const std::vector<std::string>& kname = by_object ? obj_name : grp_name;
    m.grouping = by_object ? "object (o)" : (grp_name.empty() ? "group" : "group (g)");
    std::vector<int> cell_of_key(kname.size() + 1, -1);  // key + 1 (-1: faces before any o/g)
    for (std::size_t f = 0; f + 1 < fptr.size(); ++f) {
      int& c = cell_of_key[static_cast<std::size_t>(key[f] + 1)];
      if (c < 0) {
        c = static_cast<int>(m.cells.size());
        m.cells.emplace_back();
        m.names.push_back(key[f] < 0 ? std::string("(faces before any o/g line)") : kname[key[f]]);
      }
      m.cells[c].emplace_back(fv.begin() + static_cast<long>(fptr[f]), fv.begin() + static_cast<long>(fptr[f + 1]));
    }
    if (m.pts.empty() && m.cells.empty()) throw ReadError(path + ": not a tissue file: no vertices or faces in it");
    return std::move(m);
  }
};

// The project's OBJ convention and its common variants, in one linear pass: `v x y z [w ...]`,
// `f i j k ...` with i, i/t, i//n or i/t/n and negative (relative) indices, `o NAME` / `g NAME`
// (cells are the objects when the file has any `o` line, else the groups; faces of the same name
// are one cell wherever they appear), comments, CRLF, `\` line continuation. vt, vn, s, usemtl,
// mtllib, l and p lines are ignored; free-form geometry is refused.
RawMesh read_obj(const std::string& path) {
  const std::string buf = read_whole(path);
  ObjParser P(path, buf);
  while (P.pos < buf.size()) {
    std::string_view L;
    P.next_line(L);
    const std::size_t ln = P.line;
    L = P.continued(L);
    if (const auto hash = L.find('#'); hash != std::string_view::npos) L = L.substr(0, hash);
    L = trim(L);
    if (!L.empty()) P.statement(L, ln);
  }
  return P.cells();
}

// Any other format through assimp: the cells are the scene nodes that hold meshes (a node's meshes
// are one cell: assimp splits a mesh by material), with the node transforms applied; a file whose
// meshes all hang on the root node (PLY, STL, OFF: no scene graph) has one cell per mesh.
RawMesh read_assimp(const std::string& path) {
  Assimp::Importer imp;
  // No post-processing: keep polygons as they are (no triangulation), weld ourselves.
  const aiScene* sc = imp.ReadFile(path, 0);
  if (!sc) throw ReadError(path + ": not a mesh file assimp can read (" + imp.GetErrorString() + ")");
  if (sc->mNumMeshes == 0) throw ReadError(path + ": not a tissue file: no meshes or groups found in it");
  RawMesh m;
  auto add_mesh = [&](const aiMesh* me, const aiMatrix4x4& T, std::vector<std::vector<int>>& faces) {
    const int base = static_cast<int>(m.pts.size());
    for (unsigned v = 0; v < me->mNumVertices; ++v) {
      const aiVector3D q = T * me->mVertices[v];
      m.pts.emplace_back(q.x, q.y, q.z);
    }
    for (unsigned f = 0; f < me->mNumFaces; ++f) {
      std::vector<int> l;
      for (unsigned k = 0; k < me->mFaces[f].mNumIndices; ++k) {
        if (me->mFaces[f].mIndices[k] >= me->mNumVertices)  // not every assimp loader checks
          throw InvalidInput(path + ": mesh '" + std::string(me->mName.C_Str()) + "' face " + std::to_string(f) +
                             " uses vertex " + std::to_string(me->mFaces[f].mIndices[k]) + " of " +
                             std::to_string(me->mNumVertices));
        l.push_back(base + static_cast<int>(me->mFaces[f].mIndices[k]));
      }
      faces.push_back(std::move(l));
    }
  };
  const aiNode* root = sc->mRootNode;
  bool children_hold_meshes = false;
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack;
  if (root)
    for (unsigned i = 0; i < root->mNumChildren; ++i) stack.emplace_back(root->mChildren[i], root->mTransformation);
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> nodes;  // depth first, file order
  while (!stack.empty()) {
    auto [n, T] = stack.back();
    stack.pop_back();
    const aiMatrix4x4 W = T * n->mTransformation;
    if (n->mNumMeshes) {
      children_hold_meshes = true;
      nodes.emplace_back(n, W);
    }
    for (unsigned i = n->mNumChildren; i-- > 0;) stack.emplace_back(n->mChildren[i], W);
  }
  if (!children_hold_meshes) {
    const aiMatrix4x4 T = root ? root->mTransformation : aiMatrix4x4();
    for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) {
      if (sc->mMeshes[mi]->mNumFaces == 0) continue;
      m.cells.emplace_back();
      add_mesh(sc->mMeshes[mi], T, m.cells.back());
      m.names.emplace_back(sc->mMeshes[mi]->mName.C_Str());
    }
    m.grouping = "mesh";
  } else {
    if (root->mNumMeshes) nodes.insert(nodes.begin(), {root, root->mTransformation});
    for (const auto& [n, W] : nodes) {
      std::vector<std::vector<int>> faces;
      for (unsigned i = 0; i < n->mNumMeshes; ++i) add_mesh(sc->mMeshes[n->mMeshes[i]], W, faces);
      if (faces.empty()) continue;
      m.cells.push_back(std::move(faces));
      m.names.emplace_back(n->mName.C_Str());
    }
    m.grouping = "node (mesh)";
  }
  if (m.cells.empty()) throw InvalidInput(path + ": the file contains no cells (no faces)");
  return m;
}

std::string ends_lower(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || path.find_first_of("/\\", dot) != std::string::npos) return "";
  std::string e = path.substr(dot + 1);
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// Union-find over a cell's triangles.
int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

namespace {
// Vertex -> the cells holding it, ascending (CSR), for merge_triangles.
struct VertexCells {
  std::vector<int> vptr, vidx;
  explicit VertexCells(const PolyTissue& t) {
    const int nc = static_cast<int>(t.cells.size());
    const int nv = static_cast<int>(t.points.size());
    vptr.assign(nv + 1, 0);
    std::vector<std::vector<int>> cell_verts(nc);
    for (int j = 0; j < nc; ++j) {
      auto& cv = cell_verts[j];
      for (const auto& l : t.cells[j]) cv.insert(cv.end(), l.begin(), l.end());
      std::sort(cv.begin(), cv.end());
      cv.erase(std::unique(cv.begin(), cv.end()), cv.end());
      for (int v : cv) ++vptr[v + 1];
    }
    for (int v = 0; v < nv; ++v) vptr[v + 1] += vptr[v];
    vidx.resize(vptr[nv]);
    std::vector<int> fill(vptr.begin(), vptr.end() - 1);
    for (int j = 0; j < nc; ++j)
      for (int v : cell_verts[j]) vidx[fill[v]++] = j;
  }
  bool holds(int v, int c) const {
    return std::binary_search(vidx.begin() + vptr[v], vidx.begin() + vptr[v + 1], c);
  }
  // The one cell other than `self` holding all of vs: -1 none, -2 several.
  int other_with_all(int self, std::initializer_list<int> vs) const {
    const int v0 = *vs.begin();
    int found = -1;
    for (int p = vptr[v0]; p < vptr[v0 + 1]; ++p) {
      const int c = vidx[p];
      if (c == self) continue;
      bool all = true;
      for (int v : vs) all = all && holds(v, c);
      if (all) found = found == -1 ? c : -2;
    }
    return found;
  }
};

using EdgeUse = std::unordered_map<std::uint64_t, std::array<int, 3>>;  // edge -> (count, tri, tri)

// Cell j's triangles F grouped into the patches to merge: triangles joined across an interior
// edge when they lie on the same neighbour (label), are coplanar within cos_tol, and (on the
// outer surface) the edge is not also another cell's. Groups in order of their first triangle.
std::vector<std::vector<int>> coplanar_groups(const std::vector<std::vector<int>>& F, int j,
                                              const std::vector<int>& label, const std::vector<Vec3>& normal,
                                              const VertexCells& vc, double cos_tol, EdgeUse& edges) {
  const int m = static_cast<int>(F.size());
  edges.clear();
  for (int k = 0; k < m; ++k)
    for (int i = 0; i < 3; ++i) {
      const int a = F[k][i], b = F[k][(i + 1) % 3];
      auto& e = edges[undirected_edge_key(a, b)];
      if (e[0] < 2) e[1 + e[0]] = k;
      ++e[0];
    }
  std::vector<int> parent(m);
  for (int k = 0; k < m; ++k) parent[k] = k;
  for (const auto& [key, e] : edges) {
    if (e[0] != 2) continue;  // open or non-manifold: orient_cells_outward reports it
    const int t1 = e[1], t2 = e[2];
    if (label[t1] != label[t2] || label[t1] == -2) continue;
    const auto [a, b] = edge_key_ends(key);
    // on the outer surface, an edge that another cell also has is a real edge between faces
    if (label[t1] == -1 && vc.other_with_all(j, {a, b}) != -1) continue;
    if (normal[t1].dot(normal[t2]) < cos_tol && !normal[t1].isZero() && !normal[t2].isZero()) continue;
    parent[find_root(parent, t1)] = find_root(parent, t2);
  }
  std::vector<std::vector<int>> groups;
  std::vector<int> group_of(m, -1);
  for (int k = 0; k < m; ++k) {
    int& g = group_of[find_root(parent, k)];
    if (g < 0) {
      g = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[g].push_back(k);
  }
  return groups;
}

// The boundary loop of a patch g of triangles of F, in the first triangle's direction; empty when
// the patch is not a disc (then its triangles are kept).
std::vector<int> boundary_loop(const std::vector<std::vector<int>>& F, const std::vector<int>& g) {
  std::vector<int> loop;
  std::unordered_map<std::uint64_t, int> count;
  for (int k : g)
    for (int i = 0; i < 3; ++i) {
      const int a = F[k][i], b = F[k][(i + 1) % 3];
      ++count[undirected_edge_key(a, b)];
    }
  std::unordered_map<int, std::array<int, 2>> nb;
  bool disc = true;
  int nboundary = 0;
  for (const auto& [key, c] : count) {
    if (c != 1) continue;
    ++nboundary;
    const auto [a, b] = edge_key_ends(key);
    for (auto [x, y] : {std::pair{a, b}, std::pair{b, a}}) {
      auto [it, fresh] = nb.try_emplace(x, std::array<int, 2>{y, -1});
      if (!fresh) {
        if (it->second[1] != -1) disc = false;
        it->second[1] = y;
      }
    }
  }
  if (!disc || nboundary < 3) return loop;
  // start on a boundary edge of the first triangle, in its direction
  int a = -1, b = -1;
  for (int i = 0; i < 3 && a < 0; ++i) {
    const int x = F[g[0]][i], y = F[g[0]][(i + 1) % 3];
    if (count[undirected_edge_key(x, y)] == 1) a = x, b = y;
  }
  if (a < 0) return loop;
  loop.push_back(a);
  int prev = a, cur = b;
  while (cur != a && static_cast<int>(loop.size()) <= nboundary) {
    loop.push_back(cur);
    const auto& n2 = nb[cur];
    const int nx = n2[0] == prev ? n2[1] : n2[0];
    prev = cur;
    cur = nx;
    if (cur < 0) break;
  }
  if (cur != a || static_cast<int>(loop.size()) != nboundary || loop.size() != g.size() + 2) loop.clear();
  return loop;
}

// Every polygon on a neighbour: (sorted vertices) -> (cell, neighbour), to check the matching.
using OnNeighbour = std::unordered_map<std::string, std::vector<std::pair<int, int>>>;
void note_on_neighbour(OnNeighbour& on, std::vector<int> s, int cell, int neighbour) {
  std::sort(s.begin(), s.end());
  on[std::string(reinterpret_cast<const char*>(s.data()), s.size() * sizeof(int))].emplace_back(cell, neighbour);
}

// Each polygon of a cell that lies on a neighbour is also a polygon of that neighbour.
void check_merged_faces_match(const OnNeighbour& on_neighbour, const std::string& source, double max_angle_deg) {
  for (const auto& [key, list] : on_neighbour)
    for (const auto& [a, b] : list) {
      const bool matched = std::any_of(list.begin(), list.end(), [&](const auto& q) { return q.first == b && q.second == a; });
      if (!matched)
        throw InvalidInput(source + ": cells " + std::to_string(a) + " and " + std::to_string(b) +
                           " touch (triangles of cell " + std::to_string(a) + " lie on cell " + std::to_string(b) +
                           ") but their faces do not match after merging the triangles back into polygons "
                           "(the shared face is not coplanar within " + std::to_string(max_angle_deg) +
                           " degrees, or it has vertices inside it); export polygon faces (OBJ, PLY, OFF) instead");
    }
}
}  // namespace

int merge_triangles(PolyTissue& t, double max_angle_deg, const std::string& source) {
  const int nc = static_cast<int>(t.cells.size());
  const VertexCells vc(t);
  const double cos_tol = std::cos(max_angle_deg * M_PI / 180.0);
  int merged = 0;
  OnNeighbour on_neighbour;
  EdgeUse edges;
  for (int j = 0; j < nc; ++j) {
    const auto& F = t.cells[j];
    const int m = static_cast<int>(F.size());
    std::vector<int> label(m);
    std::vector<Vec3> normal(m);
    for (int k = 0; k < m; ++k) {
      const auto& l = F[k];
      label[k] = vc.other_with_all(j, {l[0], l[1], l[2]});
      const Vec3 n = (t.points[l[1]] - t.points[l[0]]).cross(t.points[l[2]] - t.points[l[0]]);
      normal[k] = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
    }
    std::vector<std::vector<int>> out;
    for (const auto& g : coplanar_groups(F, j, label, normal, vc, cos_tol, edges)) {
      std::vector<int> loop = g.size() > 1 ? boundary_loop(F, g) : std::vector<int>{};
      if (loop.empty()) {  // a single triangle, or a patch that is not a disc: keep its triangles
        for (int k : g) {
          out.push_back(F[k]);
          if (label[k] >= 0) note_on_neighbour(on_neighbour, F[k], j, label[k]);
        }
        continue;
      }
      merged += static_cast<int>(g.size());
      if (label[g[0]] >= 0) note_on_neighbour(on_neighbour, loop, j, label[g[0]]);
      out.push_back(std::move(loop));
    }
    t.cells[j] = std::move(out);
    if (!t.kinds.empty()) t.kinds[j].assign(t.cells[j].size(), FaceKind::Unknown);
  }
  check_merged_faces_match(on_neighbour, source, max_angle_deg);
  return merged;
}

namespace {
// The file exists, is a file, is not empty and can be opened.
void check_tissue_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ReadError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw ReadError(path + ": is a directory, not a tissue file");
  if (fs::file_size(path, ec) == 0) throw ReadError(path + ": the file is empty");
  std::ifstream f(path);
  if (!f) throw ReadError(path + ": cannot open for reading");
}

// The bounding box of the points that faces use (marked in `used`); each must be finite.
Eigen::AlignedBox3d used_points_box(const RawMesh& raw, const std::string& path, std::vector<char>& used) {
  Eigen::AlignedBox3d box;
  used.assign(raw.pts.size(), 0);
  std::vector<int> owner(raw.pts.size(), -1);
  for (std::size_t j = 0; j < raw.cells.size(); ++j)
    for (const auto& l : raw.cells[j])
      for (int v : l)
        if (owner[v] < 0) owner[v] = static_cast<int>(j);
  for (std::size_t v = 0; v < raw.pts.size(); ++v) {
    if (owner[v] < 0) continue;  // not used by a face
    used[v] = 1;
    if (!raw.pts[v].allFinite())
      throw InvalidInput(path + ": vertex " + std::to_string(v) + " of cell " + std::to_string(owner[v]) + " ('" +
                         raw.names[owner[v]] + "') has a non-finite coordinate");
    box.extend(raw.pts[v]);
  }
  if (!(box.diagonal().norm() < 1e300))
    throw InvalidInput(path + ": the vertex coordinates span more than 1e300 (a corrupted file?)");
  return box;
}

// Welds the raw points by position on a hash grid into `points` (tolerance tol).
struct Welder {
  const std::vector<Vec3>& raw;
  std::vector<Vec3>& points;
  double tol;
  Vec3 corner;
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  std::vector<int> weld;
  Welder(const std::vector<Vec3>& raw_pts, std::vector<Vec3>& out, double tolerance, const Vec3& box_min)
      : raw(raw_pts), points(out), tol(tolerance), corner(box_min), weld(raw_pts.size(), -1) {
    grid.reserve(raw.size());
  }
  // grid coordinates from the box corner: at most diagonal / tol = 1 / weld_tolerance, so the
  // casts cannot overflow (p / tol could, for a tiny box far from the origin)
  std::uint64_t cell_of(const Vec3& p, int dx, int dy, int dz) const {
    const auto ix = static_cast<std::int64_t>(std::floor((p.x() - corner.x()) / tol)) + dx;
    const auto iy = static_cast<std::int64_t>(std::floor((p.y() - corner.y()) / tol)) + dy;
    const auto iz = static_cast<std::int64_t>(std::floor((p.z() - corner.z()) / tol)) + dz;
    return static_cast<std::uint64_t>(ix * 73856093) ^ static_cast<std::uint64_t>(iy * 19349663) ^
           static_cast<std::uint64_t>(iz * 83492791);
  }
  int operator()(int i) {
    if (weld[i] >= 0) return weld[i];
    const Vec3& p = raw[i];
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find(cell_of(p, dx, dy, dz));
          if (it == grid.end()) continue;
          for (int w : it->second)
            if ((points[w] - p).norm() <= tol) {
              found = w;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<int>(points.size());
      points.push_back(p);
      grid[cell_of(p, 0, 0, 0)].push_back(found);
    }
    return weld[i] = found;
  }
};

// The cells' faces over welded vertex ids into t.cells; true when every face is a triangle.
bool welded_cells(const RawMesh& raw, Welder& weld_of, const std::string& path, PolyTissue& t) {
  bool all_triangles = true;
  for (std::size_t j = 0; j < raw.cells.size(); ++j) {
    std::vector<std::vector<int>> faces;
    faces.reserve(raw.cells[j].size());
    for (std::size_t k = 0; k < raw.cells[j].size(); ++k) {
      std::vector<int> l;
      for (int r : raw.cells[j][k]) {
        const int w = weld_of(r);
        if (l.empty() || l.back() != w) l.push_back(w);
      }
      if (l.size() > 1 && l.front() == l.back()) l.pop_back();
      std::vector<int> s = l;
      std::sort(s.begin(), s.end());
      if (l.size() < 3 || std::adjacent_find(s.begin(), s.end()) != s.end())
        throw InvalidInput(path + ": cell " + std::to_string(j) + " ('" + raw.names[j] + "') face " + std::to_string(k) +
                           " is degenerate (fewer than 3 distinct vertices after welding)");
      all_triangles = all_triangles && l.size() == 3;
      faces.push_back(std::move(l));
    }
    t.cells.push_back(std::move(faces));
  }
  return all_triangles;
}

// Every cell has at least 4 faces, and the cells are oriented outward (orient_cells_outward).
void close_and_orient(PolyTissue& t, const std::vector<std::string>& names, const std::string& path,
                      const std::string& convention, const std::string& grouping) {
  for (std::size_t j = 0; j < t.cells.size(); ++j)
    if (t.cells[j].size() < 4)
      throw InvalidInput(path + ": cell " + std::to_string(j) + " ('" + names[j] + "') has " +
                         std::to_string(t.cells[j].size()) + " faces; a closed polyhedron needs at least 4 (" +
                         convention + ": are one cell's faces split over several?)");
  try {
    orient_cells_outward(t, path);
  } catch (const InvalidInput& e) {
    if (t.cells.size() == 1)
      throw InvalidInput(std::string(e.what()) + "; the file holds a single " + grouping + " with " +
                         std::to_string(t.cells.front().size()) + " faces: " + convention);
    throw InvalidInput(std::string(e.what()) + " (" + convention + ")");
  }
}
}  // namespace

PolyTissue import_tissue(const std::string& path, const ImportOptions& opt, ImportInfo* info) {
  check_tissue_file(path);
  const bool obj = ends_lower(path) == "obj" && !opt.obj_through_assimp;
  RawMesh raw = obj ? read_obj(path) : read_assimp(path);
  if (raw.cells.empty()) throw InvalidInput(path + ": the file contains no cells (no faces)");
  ImportInfo local;
  ImportInfo& inf = info ? *info : local;
  inf = ImportInfo{};
  inf.reader = obj ? "obj" : "assimp";
  inf.grouping = raw.grouping;
  inf.cells_read = static_cast<int>(raw.cells.size());
  const std::string convention = "a tissue file needs one " + std::string(obj ? "object (o) or group (g)" : "mesh or node") +
                                 " per cell, and a face shared by two cells listed in both";

  PolyTissue t;
  std::vector<char> used;
  const Eigen::AlignedBox3d box = used_points_box(raw, path, used);
  Welder weld_of(raw.pts, t.points, opt.weld_tolerance * std::max(box.diagonal().norm(), 1e-300), box.min());
  // in file order, so that a file written by export_obj comes back with the same vertex ids
  for (std::size_t v = 0; v < raw.pts.size(); ++v)
    if (used[v]) weld_of(static_cast<int>(v));
  const bool all_triangles = welded_cells(raw, weld_of, path, t);
  const std::vector<std::string> names = std::move(raw.names);
  raw = RawMesh{};
  if (all_triangles && opt.merge_triangles) {
    for (const auto& c : t.cells) inf.triangles_read += static_cast<int>(c.size());
    inf.triangles_merged = merge_triangles(t, opt.coplanar_degrees, path);
  }
  close_and_orient(t, names, path, convention, inf.grouping);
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

namespace {

// The arrays of one VTU file: ASCII text inline, or binary in the appended section, each array
// compressed as vtkZLibDataCompressor does (UInt64 header: block count, block size, size of the
// last block (0: full), compressed size of each block; then the zlib streams).
class VtuArrays {
 public:
  explicit VtuArrays(bool ascii) : ascii_(ascii) {}

  template <class T>
  void add(std::ostringstream& xml, const char* type, const std::string& name, int components,
           const std::vector<T>& v, const char* extra = "") {
    xml << "<DataArray type=\"" << type << "\" Name=\"" << name << "\"";
    if (components != 1) xml << " NumberOfComponents=\"" << components << "\"";
    xml << extra;
    if (ascii_) {
      xml << " format=\"ascii\">\n";
      for (std::size_t k = 0; k < v.size(); ++k) {
        if constexpr (std::is_same_v<T, std::uint8_t>)
          xml << static_cast<int>(v[k]);
        else
          xml << v[k];
        xml << ((k + 1) % 12 == 0 ? '\n' : ' ');
      }
      xml << "\n</DataArray>\n";
      return;
    }
    xml << " format=\"appended\" offset=\"" << appended_.size() << "\"/>\n";
    compress(reinterpret_cast<const unsigned char*>(v.data()), v.size() * sizeof(T));
  }
  const std::string& appended() const { return appended_; }

 private:
  void put64(std::uint64_t x) {
    unsigned char b[8];
    std::memcpy(b, &x, 8);
    appended_.append(reinterpret_cast<const char*>(b), 8);
  }
  void compress(const unsigned char* data, std::size_t n) {
    constexpr std::size_t kBlock = 32768;  // VTK's default block size
    const std::size_t nb = (n + kBlock - 1) / kBlock;
    std::vector<std::string> blocks(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t len = std::min(kBlock, n - k * kBlock);
      uLongf out = compressBound(static_cast<uLong>(len));
      blocks[k].resize(out);
      if (compress2(reinterpret_cast<Bytef*>(blocks[k].data()), &out, data + k * kBlock,
                    static_cast<uLong>(len), kLevel) != Z_OK)
        throw WriteError("zlib could not compress a VTU array");
      blocks[k].resize(out);
    }
    put64(nb);
    put64(kBlock);
    put64(n % kBlock);
    for (const auto& b : blocks) put64(b.size());
    for (const auto& b : blocks) appended_ += b;
  }
  static constexpr int kLevel = 5;  // vtkZLibDataCompressor's default level
  bool ascii_;
  std::string appended_;
};

}  // namespace

namespace {
// A VTU's polyhedron arrays, cells in `order`.
struct VtuCells {
  std::vector<std::int64_t> conn, offsets, faces, faceoffsets;
  std::vector<std::uint8_t> types;
};
VtuCells vtu_cells(const Compiled& c, const std::vector<int>& order) {
  VtuCells out;
  out.types.assign(order.size(), 42);  // VTK_POLYHEDRON
  for (int j : order) {
    for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p) out.conn.push_back(c.cellv_idx[p]);
    out.offsets.push_back(static_cast<std::int64_t>(out.conn.size()));
    out.faces.push_back(c.cell_face_count(j));
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      const int b = c.face_ptr[f], e = c.face_ptr[f + 1];
      out.faces.push_back(e - b);
      if (c.cell_face_sign[p] > 0)
        for (int q = b; q < e; ++q) out.faces.push_back(c.face_vtx[q]);
      else
        for (int q = e - 1; q >= b; --q) out.faces.push_back(c.face_vtx[q]);
    }
    out.faceoffsets.push_back(static_cast<std::int64_t>(out.faces.size()));
  }
  return out;
}

// Neighbours: the cells sharing a face, as ids (or file positions without ids), ascending, per
// cell in `order`; padded with -1 to the widest list (width).
struct VtuNeighbours {
  std::vector<std::int32_t> count;
  std::vector<std::int64_t> padded;
  std::size_t width = 1;
};
VtuNeighbours vtu_neighbours(const Compiled& c, const std::vector<int>& order, const std::vector<int>& slot,
                             const std::vector<std::int64_t>* ids) {
  std::vector<std::vector<std::int64_t>> nb(static_cast<std::size_t>(c.num_cells));
  auto name_of = [&](int j) -> std::int64_t { return ids ? (*ids)[j] : slot[j]; };
  for (int f : c.interior_faces) {
    nb[c.face_cell0[f]].push_back(name_of(c.face_cell1[f]));
    nb[c.face_cell1[f]].push_back(name_of(c.face_cell0[f]));
  }
  VtuNeighbours out;
  for (auto& l : nb) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    out.width = std::max(out.width, l.size());
  }
  for (int j : order) {
    out.count.push_back(static_cast<std::int32_t>(nb[j].size()));
    for (std::size_t k = 0; k < out.width; ++k) out.padded.push_back(k < nb[j].size() ? nb[j][k] : -1);
  }
  return out;
}
}  // namespace

void export_vtu(const std::string& path, const Compiled& c, const Positions& X, const CellFields& fields,
                const VtuOptions& opt) {
  static_assert(std::endian::native == std::endian::little,
                "the binary VTU writer assumes a little-endian host");
  const int nc = c.num_cells;
  for (const auto& [name, vals] : fields)
    if (static_cast<int>(vals.size()) != nc)
      throw WriteError(path + ": cell field '" + name + "' has " + std::to_string(vals.size()) +
                       " values for " + std::to_string(nc) + " cells");
  // cells in ascending order of their vertex count (stable): meshio 5 files polyhedra into blocks
  // by vertex count in order of first appearance but their cell data in ascending order
  std::vector<int> order(static_cast<std::size_t>(nc)), slot(static_cast<std::size_t>(nc));
  for (int j = 0; j < nc; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return c.cellv_ptr[a + 1] - c.cellv_ptr[a] < c.cellv_ptr[b + 1] - c.cellv_ptr[b];
  });
  for (int k = 0; k < nc; ++k) slot[order[k]] = k;
  const VtuCells cells = vtu_cells(c, order);
  const VtuNeighbours nb = vtu_neighbours(c, order, slot, opt.ids);
  std::vector<double> pts(3 * static_cast<std::size_t>(X.cols()));
  for (int v = 0; v < X.cols(); ++v)
    for (int d = 0; d < 3; ++d) pts[3 * v + d] = X(d, v);

  VtuArrays A(opt.ascii);
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?>\n"
       "<!-- turingvertex tissue: one VTK_POLYHEDRON per cell; volume_convention = 1: the cell volume "
       "(array 'volume') is the sum of fans around length-weighted face centres (docs/outputs.md), "
       "not VTK's own polyhedron volume -->\n"
       "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\""
    << (opt.ascii ? "" : " compressor=\"vtkZLibDataCompressor\"") << ">\n<UnstructuredGrid>\n<FieldData>\n";
  A.add(s, "Int32", "volume_convention", 1, std::vector<std::int32_t>{1}, " NumberOfTuples=\"1\"");
  s << "</FieldData>\n<Piece NumberOfPoints=\"" << X.cols() << "\" NumberOfCells=\"" << nc
    << "\">\n<Points>\n";
  A.add(s, "Float64", "Points", 3, pts);
  s << "</Points>\n<Cells>\n";
  A.add(s, "Int64", "connectivity", 1, cells.conn);
  A.add(s, "Int64", "offsets", 1, cells.offsets);
  A.add(s, "UInt8", "types", 1, cells.types);
  A.add(s, "Int64", "faces", 1, cells.faces);
  A.add(s, "Int64", "faceoffsets", 1, cells.faceoffsets);
  s << "</Cells>\n<CellData>\n";
  auto permuted = [&](const auto& v) {
    std::remove_cvref_t<decltype(v)> out;
    for (int j : order) out.push_back(v[j]);
    return out;
  };
  for (const auto& [name, vals] : fields) A.add(s, "Float64", name, 1, permuted(vals));
  if (opt.parent) A.add(s, "Int64", "parent", 1, permuted(*opt.parent));
  if (opt.birth_t) A.add(s, "Float64", "birth_t", 1, permuted(*opt.birth_t));
  A.add(s, "Int32", "neighbour_count", 1, nb.count);
  A.add(s, "Int64", "neighbours", static_cast<int>(nb.width), nb.padded);
  s << "</CellData>\n</Piece>\n</UnstructuredGrid>\n";
  if (!opt.ascii) s << "<AppendedData encoding=\"raw\">\n_" << A.appended() << "\n</AppendedData>\n";
  s << "</VTKFile>\n";
  write_file_atomic(path, s.str());
}

void export_assimp(const std::string& path, const std::string& format, const Compiled& c, const Positions& X,
                   bool triangulate, const std::vector<std::int64_t>* ids, int two_materials_cell) {
  auto sc = std::make_unique<aiScene>();
  sc->mNumMaterials = 2;
  sc->mMaterials = new aiMaterial*[2];
  for (int k = 0; k < 2; ++k) {
    sc->mMaterials[k] = new aiMaterial();
    const aiString name(k == 0 ? "cell" : "cell_b");
    sc->mMaterials[k]->AddProperty(&name, AI_MATKEY_NAME);
    const aiColor3D col(0.8f, 0.8f - 0.3f * static_cast<float>(k), 0.8f);
    sc->mMaterials[k]->AddProperty(&col, 1, AI_MATKEY_COLOR_DIFFUSE);
  }
  std::vector<aiMesh*> meshes;
  sc->mRootNode = new aiNode("tissue");
  sc->mRootNode->mNumChildren = static_cast<unsigned>(c.num_cells);
  sc->mRootNode->mChildren = new aiNode*[static_cast<std::size_t>(c.num_cells)];
  for (int j = 0; j < c.num_cells; ++j) {
    const std::string name = "cell_" + std::to_string(ids ? (*ids)[j] : j);
    aiNode* node = new aiNode(name);
    node->mParent = sc->mRootNode;
    sc->mRootNode->mChildren[j] = node;
    const int nf = c.cell_ptr[j + 1] - c.cell_ptr[j];
    const int parts = j == two_materials_cell ? 2 : 1;
    node->mNumMeshes = static_cast<unsigned>(parts);
    node->mMeshes = new unsigned[static_cast<std::size_t>(parts)];
    for (int part = 0; part < parts; ++part) {
      // faces [lo, hi) of the cell go to this mesh; the mesh has its own copy of their vertices
      const int lo = c.cell_ptr[j] + (part == 0 ? 0 : nf / 2), hi = part == 0 && parts == 2 ? c.cell_ptr[j] + nf / 2 : c.cell_ptr[j + 1];
      std::unordered_map<int, unsigned> local;
      std::vector<int> verts;
      std::vector<std::vector<unsigned>> faces;
      for (int p = lo; p < hi; ++p) {
        const int f = c.cell_face[p];
        std::vector<int> loop(c.face_vtx.begin() + c.face_ptr[f], c.face_vtx.begin() + c.face_ptr[f + 1]);
        if (c.cell_face_sign[p] < 0) std::reverse(loop.begin(), loop.end());
        std::vector<unsigned> l;
        for (int v : loop) {
          auto [it, fresh] = local.try_emplace(v, static_cast<unsigned>(verts.size()));
          if (fresh) verts.push_back(v);
          l.push_back(it->second);
        }
        faces.push_back(std::move(l));
      }
      aiMesh* m = new aiMesh();
      m->mName = aiString(name);
      m->mMaterialIndex = static_cast<unsigned>(part);
      m->mNumVertices = static_cast<unsigned>(verts.size());
      m->mVertices = new aiVector3D[verts.size()];
      for (std::size_t v = 0; v < verts.size(); ++v)
        m->mVertices[v] = aiVector3D(static_cast<ai_real>(X(0, verts[v])), static_cast<ai_real>(X(1, verts[v])),
                                     static_cast<ai_real>(X(2, verts[v])));
      m->mNumFaces = static_cast<unsigned>(faces.size());
      m->mFaces = new aiFace[faces.size()];
      bool tri = true;
      for (std::size_t f = 0; f < faces.size(); ++f) {
        m->mFaces[f].mNumIndices = static_cast<unsigned>(faces[f].size());
        m->mFaces[f].mIndices = new unsigned[faces[f].size()];
        std::copy(faces[f].begin(), faces[f].end(), m->mFaces[f].mIndices);
        tri = tri && faces[f].size() == 3;
      }
      m->mPrimitiveTypes = tri ? aiPrimitiveType_TRIANGLE : aiPrimitiveType_POLYGON;
      node->mMeshes[part] = static_cast<unsigned>(meshes.size());
      meshes.push_back(m);
    }
  }
  sc->mNumMeshes = static_cast<unsigned>(meshes.size());
  sc->mMeshes = new aiMesh*[meshes.size()];
  std::copy(meshes.begin(), meshes.end(), sc->mMeshes);
  Assimp::Exporter ex;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  if (ex.Export(sc.get(), format, tmp, triangulate ? aiProcess_Triangulate : 0u) != AI_SUCCESS) {
    std::remove(tmp.c_str());
    throw WriteError(path + ": assimp could not write format '" + format + "': " + ex.GetErrorString());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw WriteError(path + ": cannot rename the temporary file into place: " + ec.message());
}

std::vector<std::string> assimp_export_formats() {
  Assimp::Exporter ex;
  std::vector<std::string> out;
  for (std::size_t k = 0; k < ex.GetExportFormatCount(); ++k) {
    const aiExportFormatDesc* d = ex.GetExportFormatDescription(k);
    out.push_back(std::string(d->id) + " ." + d->fileExtension + " (" + d->description + ")");
  }
  return out;
}

}  // namespace tv

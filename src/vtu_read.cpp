#include "src/vtu_read.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <type_traits>

namespace tv {

namespace {

struct XmlArray {
  std::string name, type, format;
  int components = 1;
  std::string_view text;
};

std::string attribute(std::string_view tag, const std::string& key) {
  const std::string pat = " " + key + "=\"";
  const auto p = tag.find(pat);
  if (p == std::string_view::npos) return {};
  const auto b = p + pat.size();
  const auto e = tag.find('"', b);
  return e == std::string_view::npos ? std::string() : std::string(tag.substr(b, e - b));
}

// The text between <open...> and </close> (the element's body), or empty when absent.
std::string_view section(std::string_view doc, const std::string& name, std::string_view* open_tag = nullptr) {
  const auto b = doc.find("<" + name);
  if (b == std::string_view::npos) return {};
  const auto gt = doc.find('>', b);
  if (gt == std::string_view::npos) return {};
  if (open_tag) *open_tag = doc.substr(b, gt - b + 1);
  if (doc[gt - 1] == '/') return {};  // <CellData/>
  const auto e = doc.find("</" + name + ">", gt);
  if (e == std::string_view::npos) return {};
  return doc.substr(gt + 1, e - gt - 1);
}

// A non-negative count attribute in [lo, hi] (strict: digits only, no overflow).
long count_attribute(const std::string& text, const std::string& path, const std::string& what, long lo,
                     long hi) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end == text.c_str() || *end || errno == ERANGE)
    throw ReadError(path + ": " + what + " = \"" + text.substr(0, 24) + "\" is not an integer");
  if (v < lo || v > hi)
    throw InvalidInput(path + ": " + what + " = " + std::to_string(v) + " is out of range [" +
                       std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::vector<XmlArray> arrays(std::string_view body, const std::string& path) {
  std::vector<XmlArray> out;
  std::size_t pos = 0;
  while ((pos = body.find("<DataArray", pos)) != std::string_view::npos) {
    const auto gt = body.find('>', pos);
    if (gt == std::string_view::npos) throw ReadError(path + ": unterminated <DataArray> tag");
    const std::string_view tag = body.substr(pos, gt - pos + 1);
    XmlArray a;
    a.name = attribute(tag, "Name");
    a.type = attribute(tag, "type");
    a.format = attribute(tag, "format");
    const std::string nc = attribute(tag, "NumberOfComponents");
    a.components =
        nc.empty() ? 1 : count_attribute(nc, path, "array '" + a.name + "' NumberOfComponents", 1, 64);
    if (tag[tag.size() - 2] == '/') {
      pos = gt + 1;
      out.push_back(a);
      continue;
    }
    const auto e = body.find("</DataArray>", gt);
    if (e == std::string_view::npos) throw ReadError(path + ": array '" + a.name + "' has no </DataArray>");
    a.text = body.substr(gt + 1, e - gt - 1);
    if (a.format != "ascii")
      throw ReadError(path + ": array '" + a.name + "' is in format '" + a.format +
                      "'; only ASCII VTU (as turingvertex writes it) can be read");
    out.push_back(a);
    pos = e;
  }
  return out;
}

template <class T>
std::vector<T> numbers(const XmlArray& a, const std::string& path) {
  std::vector<T> v;
  const std::string s(a.text);
  const char* p = s.c_str();
  char* end = nullptr;
  while (true) {
    while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') ++p;
    if (!*p) break;
    errno = 0;
    if constexpr (std::is_floating_point_v<T>) {
      const double x = std::strtod(p, &end);
      if (end == p) throw ReadError(path + ": array '" + a.name + "' holds a non-number near '" + std::string(p, std::min<std::size_t>(12, std::strlen(p))) + "'");
      if (!std::isfinite(x))
        throw InvalidInput(path + ": array '" + a.name + "' value " + std::to_string(v.size()) +
                           " is not finite");
      v.push_back(static_cast<T>(x));
    } else {
      const long long x = std::strtoll(p, &end, 10);
      if (end == p || errno == ERANGE)
        throw ReadError(path + ": array '" + a.name + "' holds a non-integer near '" + std::string(p, std::min<std::size_t>(12, std::strlen(p))) + "'");
      v.push_back(static_cast<T>(x));
    }
    p = end;
  }
  return v;
}

const XmlArray* named(const std::vector<XmlArray>& as, const std::string& name) {
  for (const auto& a : as)
    if (a.name == name) return &a;
  return nullptr;
}

}  // namespace

VtuTissue read_vtu(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError("cannot open '" + path + "'");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string doc_s = buf.str();
  const std::string_view doc(doc_s);
  std::string_view vtk_tag;
  section(doc, "VTKFile", &vtk_tag);
  if (vtk_tag.empty() || attribute(vtk_tag, "type") != "UnstructuredGrid")
    throw ReadError(path + ": not a VTK XML UnstructuredGrid file (.vtu)");
  if (doc.find("<AppendedData") != std::string_view::npos)
    throw ReadError(path + ": appended (binary) VTU data cannot be read; only ASCII VTU as turingvertex writes it");
  std::string_view piece_tag;
  const std::string_view piece = section(doc, "Piece", &piece_tag);
  if (piece_tag.empty()) throw ReadError(path + ": no <Piece> in the file");
  if (doc.find("<Piece", doc.find("</Piece>")) != std::string_view::npos)
    throw ReadError(path + ": more than one <Piece>; only single-piece VTU files can be read");
  // counts are bounded by what the file can hold (at least 2 characters per number), so a
  // corrupted count cannot make the reader allocate without bound
  const long cap = static_cast<long>(std::min<std::size_t>(doc.size() / 2 + 1, 1000000000));
  const long npts = count_attribute(attribute(piece_tag, "NumberOfPoints"), path, "<Piece> NumberOfPoints", 1,
                                    std::min(cap / 3, static_cast<long>(std::numeric_limits<int>::max())));
  const long ncells = count_attribute(attribute(piece_tag, "NumberOfCells"), path, "<Piece> NumberOfCells", 1,
                                      std::min(cap, static_cast<long>(std::numeric_limits<int>::max())));

  const auto pts_arrays = arrays(section(piece, "Points"), path);
  if (pts_arrays.empty()) throw ReadError(path + ": no <Points> array");
  const auto coords = numbers<double>(pts_arrays[0], path);
  if (pts_arrays[0].components != 3 || coords.size() != 3 * static_cast<std::size_t>(npts))
    throw ReadError(path + ": <Points> has " + std::to_string(coords.size()) + " numbers, expected 3 x " +
                    std::to_string(npts));
  VtuTissue out;
  out.polys.points.resize(npts);
  for (long i = 0; i < npts; ++i) {
    out.polys.points[i] = Vec3(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
    if (!out.polys.points[i].allFinite())
      throw InvalidInput(path + ": point " + std::to_string(i) + " has a non-finite coordinate");
  }

  const auto cell_arrays = arrays(section(piece, "Cells"), path);
  const XmlArray* types_a = named(cell_arrays, "types");
  const XmlArray* faces_a = named(cell_arrays, "faces");
  const XmlArray* faceoff_a = named(cell_arrays, "faceoffsets");
  if (!types_a) throw ReadError(path + ": <Cells> has no 'types' array");
  const auto types = numbers<long long>(*types_a, path);
  if (static_cast<long>(types.size()) != ncells)
    throw ReadError(path + ": 'types' has " + std::to_string(types.size()) + " entries for " + std::to_string(ncells) +
                    " cells");
  for (long j = 0; j < ncells; ++j)
    if (types[j] != 42)
      throw ReadError(path + ": cell " + std::to_string(j) + " has VTK type " + std::to_string(types[j]) +
                      "; a tissue VTU holds polyhedra (type 42) only");
  if (!faces_a) throw ReadError(path + ": <Cells> has no 'faces' array (polyhedral cells need one)");
  const auto faces = numbers<long long>(*faces_a, path);
  std::vector<long long> faceoff;
  if (faceoff_a) faceoff = numbers<long long>(*faceoff_a, path);
  if (faceoff_a && static_cast<long>(faceoff.size()) != ncells)
    throw ReadError(path + ": 'faceoffsets' has " + std::to_string(faceoff.size()) + " entries for " +
                    std::to_string(ncells) + " cells");

  // The faces stream: per cell, its face count, then per face its size and vertex ids.
  std::size_t p = 0;
  auto next = [&](long j) -> long long {
    if (p >= faces.size()) throw ReadError(path + ": 'faces' ends inside cell " + std::to_string(j));
    return faces[p++];
  };
  out.polys.cells.resize(ncells);
  for (long j = 0; j < ncells; ++j) {
    const long long nf = next(j);
    if (nf < 4) throw InvalidInput(path + ": cell " + std::to_string(j) + " has " + std::to_string(nf) + " faces (a closed cell needs 4 or more)");
    // each face takes at least 4 more numbers of the stream (its size and 3 vertex ids)
    if (static_cast<unsigned long long>(nf) > (faces.size() - p) / 4)
      throw ReadError(path + ": 'faces' of cell " + std::to_string(j) + " declares " + std::to_string(nf) +
                      " faces, more than the remaining " + std::to_string(faces.size() - p) +
                      " numbers can hold");
    auto& cell = out.polys.cells[j];
    cell.resize(nf);
    for (long long f = 0; f < nf; ++f) {
      const long long nv = next(j);
      if (nv < 3) throw InvalidInput(path + ": cell " + std::to_string(j) + " face " + std::to_string(f) + " has " + std::to_string(nv) + " vertices");
      if (static_cast<unsigned long long>(nv) > faces.size() - p)
        throw ReadError(path + ": 'faces' of cell " + std::to_string(j) + " face " + std::to_string(f) +
                        " declares " + std::to_string(nv) + " vertices, more than the stream holds");
      for (long long k = 0; k < nv; ++k) {
        const long long v = next(j);
        if (v < 0 || v >= npts)
          throw InvalidInput(path + ": cell " + std::to_string(j) + " face " + std::to_string(f) + " uses point " +
                             std::to_string(v) + " (there are " + std::to_string(npts) + ")");
        cell[f].push_back(static_cast<int>(v));
      }
    }
    if (faceoff_a && faceoff[j] != static_cast<long long>(p))
      throw ReadError(path + ": 'faceoffsets' of cell " + std::to_string(j) + " is " + std::to_string(faceoff[j]) +
                      " but its faces end at " + std::to_string(p));
  }
  if (p != faces.size()) throw ReadError(path + ": 'faces' has " + std::to_string(faces.size() - p) + " numbers after the last cell");

  std::string_view cd_tag;
  const std::string_view cd = section(piece, "CellData", &cd_tag);
  for (const auto& a : arrays(cd, path)) {
    if (a.components != 1 || a.name.empty()) continue;  // vectors are not colour fields
    auto v = numbers<double>(a, path);
    if (static_cast<long>(v.size()) != ncells)
      throw ReadError(path + ": cell data '" + a.name + "' has " + std::to_string(v.size()) + " values for " +
                      std::to_string(ncells) + " cells");
    out.fields.emplace_back(a.name, std::move(v));
  }
  orient_cells_outward(out.polys, path);
  return out;
}

}  // namespace tv

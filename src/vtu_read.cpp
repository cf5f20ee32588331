#include "src/vtu_read.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <type_traits>

namespace tv {

namespace {

std::string slurp_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError("cannot open '" + path + "'");
  std::stringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw ReadError(path + ": read failed");
  return buf.str();
}

// ---------------------------------------------------------------------------------------------
// Binary numbers: the VTK scalar types, either byte order.

struct NumType {
  int size = 0;   // bytes per value
  char kind = 0;  // 'i' signed, 'u' unsigned, 'f' floating point
  bool known() const { return size > 0; }
};

NumType xml_type(const std::string& t) {
  if (t == "Int8") return {1, 'i'};
  if (t == "UInt8") return {1, 'u'};
  if (t == "Int16") return {2, 'i'};
  if (t == "UInt16") return {2, 'u'};
  if (t == "Int32") return {4, 'i'};
  if (t == "UInt32") return {4, 'u'};
  if (t == "Int64") return {8, 'i'};
  if (t == "UInt64") return {8, 'u'};
  if (t == "Float32") return {4, 'f'};
  if (t == "Float64") return {8, 'f'};
  return {};
}

std::uint64_t load_uint(const unsigned char* p, int size, bool big) {
  std::uint64_t x = 0;
  for (int k = 0; k < size; ++k) x |= static_cast<std::uint64_t>(p[big ? size - 1 - k : k]) << (8 * k);
  return x;
}

// One value as double (floating) or long long (integer); `ok` false for an unsigned value beyond
// the long long range.
template <class T>
T load_value(const unsigned char* p, NumType t, bool big, bool& ok) {
  const std::uint64_t u = load_uint(p, t.size, big);
  if (t.kind == 'f') {
    double x;
    if (t.size == 4) {
      float f;
      const auto b = static_cast<std::uint32_t>(u);
      std::memcpy(&f, &b, 4);
      x = f;
    } else {
      std::memcpy(&x, &u, 8);
    }
    if constexpr (std::is_floating_point_v<T>)
      return x;
    else {
      ok = std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 9e18;
      return ok ? static_cast<T>(x) : 0;
    }
  }
  long long v;
  if (t.kind == 'u') {
    ok = u <= static_cast<std::uint64_t>(std::numeric_limits<long long>::max());
    v = static_cast<long long>(u);
  } else {
    const int bits = 8 * t.size;
    v = bits == 64
            ? static_cast<long long>(u)
            : static_cast<long long>((u ^ (1ULL << (bits - 1))) - (1ULL << (bits - 1)));  // sign-extend
  }
  return static_cast<T>(v);
}

// ---------------------------------------------------------------------------------------------
// XML: a minimal scanner for the VTK file layout (elements found by name, attributes by key).

bool name_ends(char c) { return c == ' ' || c == '>' || c == '/' || c == '\n' || c == '\r' || c == '\t'; }

// Position of the element <name ...> (exact name) at or after `from`, npos when absent.
std::size_t find_element(std::string_view doc, std::string_view name, std::size_t from = 0) {
  while (true) {
    const auto p = doc.find(name, from);
    if (p == std::string_view::npos) return p;
    if (p > 0 && doc[p - 1] == '<' && p + name.size() < doc.size() && name_ends(doc[p + name.size()]))
      return p - 1;
    from = p + 1;
  }
}

std::string attribute(std::string_view tag, const std::string& key) {
  std::size_t from = 0;
  while (true) {
    const auto p = tag.find(key + "=", from);
    if (p == std::string_view::npos) return {};
    from = p + 1;
    if (p == 0 || !std::isspace(static_cast<unsigned char>(tag[p - 1]))) continue;
    const auto q = p + key.size() + 1;
    if (q >= tag.size() || (tag[q] != '"' && tag[q] != '\'')) continue;
    const auto e = tag.find(tag[q], q + 1);
    return e == std::string_view::npos ? std::string() : std::string(tag.substr(q + 1, e - q - 1));
  }
}

// The body of the first element <name> in doc (between its open tag and </name>), empty when
// absent or self-closing; its open tag in *open_tag.
std::string_view section(std::string_view doc, std::string_view name, std::string_view* open_tag = nullptr) {
  const auto b = find_element(doc, name);
  if (b == std::string_view::npos) return {};
  const auto gt = doc.find('>', b);
  if (gt == std::string_view::npos) return {};
  if (open_tag) *open_tag = doc.substr(b, gt - b + 1);
  if (doc[gt - 1] == '/') return {};  // <CellData/>
  const auto e = doc.find("</" + std::string(name) + ">", gt);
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

// The text of an ASCII array without its child elements (ParaView's <InformationKey> blocks with
// their <Value> numbers) and comments.
std::string text_only(std::string_view body) {
  std::string out;
  int depth = 0;
  for (std::size_t i = 0; i < body.size();) {
    if (body[i] != '<') {
      if (depth == 0) out += body[i];
      ++i;
      continue;
    }
    if (body.substr(i, 4) == "<!--") {
      const auto e = body.find("-->", i);
      i = e == std::string_view::npos ? body.size() : e + 3;
      continue;
    }
    const auto gt = body.find('>', i);
    if (gt == std::string_view::npos) break;
    if (body[i + 1] == '/')
      depth = std::max(0, depth - 1);
    else if (body[gt - 1] != '/' && body[i + 1] != '?' && body[i + 1] != '!')
      ++depth;
    out += ' ';
    i = gt + 1;
  }
  return out;
}

// Base64 decoded quantum by quantum, so that separately encoded (padded) header and data, as VTK
// writes them, and one joint encoding both decode. Stops at '<' or the end of the text.
class Base64 {
 public:
  Base64(std::string_view text, std::size_t pos) : s_(text), pos_(pos) {}
  // Makes at least n bytes available; false when the text ends first.
  bool fill(std::size_t n) {
    while (out_.size() < n) {
      int q[4], got = 0, pad = 0;
      while (got < 4) {
        if (pos_ >= s_.size() || s_[pos_] == '<') return false;
        const char c = s_[pos_++];
        if (std::isspace(static_cast<unsigned char>(c))) continue;
        int v;
        if (c >= 'A' && c <= 'Z')
          v = c - 'A';
        else if (c >= 'a' && c <= 'z')
          v = c - 'a' + 26;
        else if (c >= '0' && c <= '9')
          v = c - '0' + 52;
        else if (c == '+')
          v = 62;
        else if (c == '/')
          v = 63;
        else if (c == '=' && got >= 2) {
          v = 0;
          ++pad;
        } else
          throw std::invalid_argument(std::string("'") + c + "' is not a base64 character");
        if (pad && c != '=') throw std::invalid_argument("base64 data after '=' padding");
        q[got++] = v;
      }
      const std::uint32_t w = (q[0] << 18) | (q[1] << 12) | (q[2] << 6) | q[3];
      out_ += static_cast<char>((w >> 16) & 0xff);
      if (pad < 2) out_ += static_cast<char>((w >> 8) & 0xff);
      if (pad < 1) out_ += static_cast<char>(w & 0xff);
    }
    return true;
  }
  const unsigned char* data() const { return reinterpret_cast<const unsigned char*>(out_.data()); }

 private:
  std::string_view s_;
  std::size_t pos_;
  std::string out_;
};

// The file-wide settings of an XML VTK file.
struct XmlFile {
  std::string path;
  bool big = false;           // byte_order="BigEndian"
  int header = 4;             // header_type UInt32 (default) or UInt64
  bool zlib = false;          // compressor="vtkZLibDataCompressor"
  std::string_view appended;  // appended data after its '_' (raw bytes or base64 text)
  bool appended_base64 = false;
  bool has_appended = false;
  std::size_t max_bytes = 0;  // bound on any decoded array (a corrupt header cannot allocate more)
};

struct XmlArray {
  std::string name, type, format;
  int components = 1;
  long long offset = -1;
  std::string_view text;
};

std::vector<XmlArray> arrays(std::string_view body, const std::string& path) {
  std::vector<XmlArray> out;
  std::size_t pos = 0;
  while ((pos = find_element(body, "DataArray", pos)) != std::string_view::npos) {
    const auto gt = body.find('>', pos);
    if (gt == std::string_view::npos) throw ReadError(path + ": unterminated <DataArray> tag");
    const std::string_view tag = body.substr(pos, gt - pos + 1);
    XmlArray a;
    a.name = attribute(tag, "Name");
    a.type = attribute(tag, "type");
    a.format = attribute(tag, "format");
    if (a.format.empty()) a.format = "ascii";
    const std::string nc = attribute(tag, "NumberOfComponents");
    a.components =
        nc.empty() ? 1 : count_attribute(nc, path, "array '" + a.name + "' NumberOfComponents", 1, 1 << 20);
    if (a.format == "appended")
      a.offset = count_attribute(attribute(tag, "offset"), path, "array '" + a.name + "' offset", 0,
                                 std::numeric_limits<long>::max());
    else if (a.format != "ascii" && a.format != "binary")
      throw ReadError(path + ": array '" + a.name + "' has format '" + a.format +
                      "' (VTK knows ascii, binary and appended)");
    if (tag[tag.size() - 2] == '/') {
      pos = gt + 1;
      out.push_back(a);
      continue;
    }
    const auto e = body.find("</DataArray>", gt);
    if (e == std::string_view::npos) throw ReadError(path + ": array '" + a.name + "' has no </DataArray>");
    a.text = body.substr(gt + 1, e - gt - 1);
    out.push_back(a);
    pos = e;
  }
  return out;
}

// The uncompressed bytes of a binary array: a header (byte count, or the zlib block table) and
// the data, read through `need(n)` (a pointer to the first n bytes of the array's encoding).
template <class Need>
std::string payload(const XmlArray& a, const XmlFile& f, Need need) {
  const std::string what = f.path + ": array '" + a.name + "'";
  const int h = f.header;
  auto word = [&](const unsigned char* p, std::size_t k) { return load_uint(p + k * h, h, f.big); };
  if (!f.zlib) {
    const std::uint64_t n = word(need(h, "its header"), 0);
    if (n > f.max_bytes)
      throw ReadError(what + " declares " + std::to_string(n) + " bytes, more than the file can hold");
    const unsigned char* p = need(h + n, std::to_string(n) + " bytes of data");
    return std::string(reinterpret_cast<const char*>(p + h), n);
  }
  const std::uint64_t nb = word(need(h, "its compression header"), 0);
  if (nb > f.max_bytes / h)
    throw ReadError(what + " declares " + std::to_string(nb) +
                    " compressed blocks, more than the file can hold");
  const std::size_t head = static_cast<std::size_t>((3 + nb) * h);
  const unsigned char* p = need(head, "its table of " + std::to_string(nb) + " compressed blocks");
  const std::uint64_t bs = word(p, 1), last = word(p, 2);
  if (nb > 0 && (bs == 0 || last > bs || bs > f.max_bytes))
    throw ReadError(what + ": corrupt compression header (block size " + std::to_string(bs) +
                    ", last block " + std::to_string(last) + ")");
  const std::uint64_t total = nb == 0 ? 0 : (nb - 1) * bs + (last ? last : bs);
  std::uint64_t csum = 0;
  for (std::uint64_t k = 0; k < nb; ++k) {
    csum += word(p, 3 + k);
    if (csum > f.max_bytes) throw ReadError(what + ": compressed blocks larger than the file");
  }
  if (total > f.max_bytes)
    throw ReadError(what + " declares " + std::to_string(total) +
                    " uncompressed bytes, more than zlib can make of the file");
  p = need(head + csum, std::to_string(csum) + " bytes of compressed data");
  std::string out(total, '\0');
  std::uint64_t at = head, to = 0;
  for (std::uint64_t k = 0; k < nb; ++k) {
    const std::uint64_t c = word(p, 3 + k);
    const std::uint64_t want = k + 1 == nb ? total - to : bs;
    uLongf got = static_cast<uLongf>(want);
    const int rc = uncompress(reinterpret_cast<Bytef*>(out.data() + to), &got, p + at, static_cast<uLong>(c));
    if (rc != Z_OK || got != want)
      throw ReadError(what + ": zlib block " + std::to_string(k) + " is corrupt (" +
                      (rc == Z_OK ? "wrong size" : zError(rc)) + ")");
    at += c;
    to += want;
  }
  return out;
}

std::string binary_bytes(const XmlArray& a, const XmlFile& f) {
  const std::string what = f.path + ": array '" + a.name + "'";
  try {
    if (a.format == "binary") {
      Base64 b(a.text, 0);
      return payload(a, f, [&](std::size_t n, const std::string& part) {
        if (!b.fill(n)) throw ReadError(what + " (inline base64) ends before " + part);
        return b.data();
      });
    }
    if (!f.has_appended) throw ReadError(what + " is 'appended' but the file has no <AppendedData>");
    if (f.appended_base64) {
      if (static_cast<std::size_t>(a.offset) > f.appended.size())
        throw ReadError(what + ": offset " + std::to_string(a.offset) + " is past the appended data");
      Base64 b(f.appended, static_cast<std::size_t>(a.offset));
      return payload(a, f, [&](std::size_t n, const std::string& part) {
        if (!b.fill(n)) throw ReadError(what + " (appended base64) ends before " + part);
        return b.data();
      });
    }
    return payload(a, f, [&](std::size_t n, const std::string& part) {
      if (static_cast<std::size_t>(a.offset) > f.appended.size() ||
          n > f.appended.size() - static_cast<std::size_t>(a.offset))
        throw ReadError(what + " (appended raw, offset " + std::to_string(a.offset) + ") ends before " +
                        part);
      return reinterpret_cast<const unsigned char*>(f.appended.data()) + a.offset;
    });
  } catch (const std::invalid_argument& e) {
    throw ReadError(what + ": " + e.what());
  }
}

template <class T>
std::vector<T> numbers(const XmlArray& a, const XmlFile& f) {
  const std::string& path = f.path;
  std::vector<T> v;
  const NumType t = xml_type(a.type);
  if (!t.known())
    throw ReadError(path + ": array '" + a.name + "' has type '" + a.type +
                    "', not a number type VTK writes");
  if (a.format != "ascii") {
    const std::string b = binary_bytes(a, f);
    if (b.size() % t.size)
      throw ReadError(path + ": array '" + a.name + "' holds " + std::to_string(b.size()) +
                      " bytes, not a multiple of " + std::to_string(t.size) + " (" + a.type + ")");
    v.reserve(b.size() / t.size);
    const auto* p = reinterpret_cast<const unsigned char*>(b.data());
    for (std::size_t k = 0; k < b.size() / t.size; ++k) {
      bool ok = true;
      const T x = load_value<T>(p + k * t.size, t, f.big, ok);
      if (!ok)
        throw ReadError(path + ": array '" + a.name + "' value " + std::to_string(k) +
                        " is not an integer in range");
      if constexpr (std::is_floating_point_v<T>)
        if (!std::isfinite(x))
          throw InvalidInput(path + ": array '" + a.name + "' value " + std::to_string(k) + " is not finite");
      v.push_back(x);
    }
    return v;
  }
  const std::string s = text_only(a.text);
  const char* p = s.c_str();
  char* end = nullptr;
  while (true) {
    while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') ++p;
    if (!*p) break;
    errno = 0;
    if constexpr (std::is_floating_point_v<T>) {
      const double x = std::strtod(p, &end);
      if (end == p)
        throw ReadError(path + ": array '" + a.name + "' holds a non-number near '" +
                        std::string(p, std::min<std::size_t>(12, std::strlen(p))) + "'");
      if (!std::isfinite(x))
        throw InvalidInput(path + ": array '" + a.name + "' value " + std::to_string(v.size()) +
                           " is not finite");
      v.push_back(static_cast<T>(x));
    } else {
      const long long x = std::strtoll(p, &end, 10);
      if (end == p || errno == ERANGE)
        throw ReadError(path + ": array '" + a.name + "' holds a non-integer near '" +
                        std::string(p, std::min<std::size_t>(12, std::strlen(p))) + "'");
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

// ---------------------------------------------------------------------------------------------
// Both formats: points, cell types and the polyhedron face stream into a tissue.

// `faces`: per cell its face count, then per face its size and point ids; `faceoff` (may be empty)
// the stream's end after each cell, as the file states it.
void assemble(VtuTissue& out, const std::string& path, const std::vector<double>& coords, long npts,
              const std::vector<long long>& types, const std::vector<long long>& faces,
              const std::vector<long long>* faceoff) {
  const long ncells = static_cast<long>(types.size());
  if (coords.size() != 3 * static_cast<std::size_t>(npts))
    throw ReadError(path + ": the points hold " + std::to_string(coords.size()) + " numbers, expected 3 x " +
                    std::to_string(npts));
  out.polys.points.resize(npts);
  for (long i = 0; i < npts; ++i) {
    out.polys.points[i] = Vec3(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
    if (!out.polys.points[i].allFinite())
      throw InvalidInput(path + ": point " + std::to_string(i) + " has a non-finite coordinate");
  }
  for (long j = 0; j < ncells; ++j)
    if (types[j] != 42)
      throw ReadError(path + ": cell " + std::to_string(j) + " has VTK type " + std::to_string(types[j]) +
                      "; a tissue file holds polyhedra (VTK_POLYHEDRON, type 42) only");
  std::size_t p = 0;
  auto next = [&](long j) -> long long {
    if (p >= faces.size()) throw ReadError(path + ": the face stream ends inside cell " + std::to_string(j));
    return faces[p++];
  };
  out.polys.cells.resize(ncells);
  for (long j = 0; j < ncells; ++j) {
    const long long nf = next(j);
    if (nf < 4)
      throw InvalidInput(path + ": cell " + std::to_string(j) + " has " + std::to_string(nf) +
                         " faces (a closed cell needs 4 or more)");
    // each face takes at least 4 more numbers of the stream (its size and 3 vertex ids)
    if (static_cast<unsigned long long>(nf) > (faces.size() - p) / 4)
      throw ReadError(path + ": 'faces' of cell " + std::to_string(j) + " declares " + std::to_string(nf) +
                      " faces, more than the remaining " + std::to_string(faces.size() - p) +
                      " numbers can hold");
    auto& cell = out.polys.cells[j];
    cell.resize(nf);
    for (long long f = 0; f < nf; ++f) {
      const long long nv = next(j);
      if (nv < 3)
        throw InvalidInput(path + ": cell " + std::to_string(j) + " face " + std::to_string(f) + " has " +
                           std::to_string(nv) + " vertices");
      if (static_cast<unsigned long long>(nv) > faces.size() - p)
        throw ReadError(path + ": 'faces' of cell " + std::to_string(j) + " face " + std::to_string(f) +
                        " declares " + std::to_string(nv) + " vertices, more than the stream holds");
      for (long long k = 0; k < nv; ++k) {
        const long long v = next(j);
        if (v < 0 || v >= npts)
          throw InvalidInput(path + ": cell " + std::to_string(j) + " face " + std::to_string(f) +
                             " uses point " + std::to_string(v) + " (there are " + std::to_string(npts) +
                             ")");
        cell[f].push_back(static_cast<int>(v));
      }
    }
    if (faceoff && (*faceoff)[j] != static_cast<long long>(p))
      throw ReadError(path + ": 'faceoffsets' of cell " + std::to_string(j) + " is " +
                      std::to_string((*faceoff)[j]) + " but its faces end at " + std::to_string(p));
  }
  if (p != faces.size())
    throw ReadError(path + ": the face stream has " + std::to_string(faces.size() - p) +
                    " numbers after the last cell");
  orient_cells_outward(out.polys, path);
}

}  // namespace

namespace {

// The XML part of the document: where the appended data begins (raw bytes may hold anything),
// the document ends; f learns the appended block's place and encoding.
std::string_view split_appended(std::string_view doc, XmlFile& f) {
  const std::string& path = f.path;
  // the XML ends where the appended data begins (raw bytes may hold anything)
  const auto app = find_element(doc, "AppendedData");
  if (app != std::string_view::npos) {
    const auto gt = doc.find('>', app);
    if (gt == std::string_view::npos) throw ReadError(path + ": unterminated <AppendedData> tag");
    const std::string enc = attribute(doc.substr(app, gt - app + 1), "encoding");
    if (enc != "raw" && enc != "base64")
      throw ReadError(path + ": <AppendedData> has encoding '" + enc + "' (VTK writes raw or base64)");
    const auto us = doc.find('_', gt);
    if (us == std::string_view::npos) throw ReadError(path + ": <AppendedData> has no '_' before its data");
    f.has_appended = true;
    f.appended_base64 = enc == "base64";
    f.appended = doc.substr(us + 1);
    doc = doc.substr(0, app);
  }
  return doc;
}

// <VTKFile>: type, byte order, header type, compressor into f.
void read_vtkfile_tag(std::string_view doc, std::size_t file_size, XmlFile& f) {
  const std::string& path = f.path;
  std::string_view vtk_tag;
  section(doc, "VTKFile", &vtk_tag);
  if (vtk_tag.empty() || attribute(vtk_tag, "type") != "UnstructuredGrid")
    throw ReadError(path + ": not a VTK XML UnstructuredGrid file (.vtu)");
  const std::string order = attribute(vtk_tag, "byte_order"), header = attribute(vtk_tag, "header_type"),
                    compressor = attribute(vtk_tag, "compressor");
  if (order == "BigEndian")
    f.big = true;
  else if (!order.empty() && order != "LittleEndian")
    throw ReadError(path + ": byte_order '" + order + "' is neither LittleEndian nor BigEndian");
  if (header == "UInt64")
    f.header = 8;
  else if (!header.empty() && header != "UInt32")
    throw ReadError(path + ": header_type '" + header + "' is neither UInt32 nor UInt64");
  if (compressor == "vtkZLibDataCompressor")
    f.zlib = true;
  else if (!compressor.empty())
    throw ReadError(
        path + ": compressor '" + compressor +
        "' cannot be read (only vtkZLibDataCompressor; in ParaView save with Compressor Type ZLib or None)");
  // zlib inflates at most ~1032:1, so no array decodes to more than this
  f.max_bytes = (f.zlib ? 1100 : 1) * file_size + 64;
}

// <Cells>: the types, the face stream and the face offsets (empty when absent) of ncells polyhedra.
void read_cell_arrays(std::string_view piece, const XmlFile& f, long ncells, std::vector<long long>& types,
                      std::vector<long long>& faces, std::vector<long long>& faceoff, bool& has_faceoff) {
  const std::string& path = f.path;
  const auto cell_arrays = arrays(section(piece, "Cells"), path);
  const XmlArray* types_a = named(cell_arrays, "types");
  const XmlArray* faces_a = named(cell_arrays, "faces");
  const XmlArray* faceoff_a = named(cell_arrays, "faceoffsets");
  if (!types_a) throw ReadError(path + ": <Cells> has no 'types' array");
  types = numbers<long long>(*types_a, f);
  if (static_cast<long>(types.size()) != ncells)
    throw ReadError(path + ": 'types' has " + std::to_string(types.size()) + " entries for " +
                    std::to_string(ncells) + " cells");
  if (!faces_a) {
    if (named(cell_arrays, "polyhedron_to_faces"))
      throw ReadError(path +
                      ": polyhedra in VTK 9.4's layout (polyhedron_to_faces, face_connectivity) cannot be "
                      "read; save with ParaView <= 5.12 or meshio");
    for (long j = 0; j < ncells; ++j)
      if (types[j] != 42)
        throw ReadError(path + ": cell " + std::to_string(j) + " has VTK type " + std::to_string(types[j]) +
                        "; a tissue file holds polyhedra (VTK_POLYHEDRON, type 42) only");
    throw ReadError(path + ": <Cells> has no 'faces' array (polyhedral cells need one)");
  }
  faces = numbers<long long>(*faces_a, f);
  has_faceoff = faceoff_a != nullptr;
  if (faceoff_a) faceoff = numbers<long long>(*faceoff_a, f);
  if (faceoff_a && static_cast<long>(faceoff.size()) != ncells)
    throw ReadError(path + ": 'faceoffsets' has " + std::to_string(faceoff.size()) + " entries for " +
                    std::to_string(ncells) + " cells");
}

}  // namespace

VtuTissue read_vtu(const std::string& path) {
  const std::string doc_s = slurp_file(path);
  XmlFile f;
  f.path = path;
  const std::string_view doc = split_appended(std::string_view(doc_s), f);
  read_vtkfile_tag(doc, doc_s.size(), f);

  std::string_view piece_tag;
  const std::string_view piece = section(doc, "Piece", &piece_tag);
  if (piece_tag.empty()) throw ReadError(path + ": no <Piece> in the file");
  if (find_element(doc, "Piece", doc.find("</Piece>")) != std::string_view::npos)
    throw ReadError(path + ": more than one <Piece>; only single-piece VTU files can be read");
  // counts are bounded by what the file can hold (at least 2 characters per ASCII number, or a
  // byte of compressed data per ~1000 bytes), so a corrupted count cannot make the reader allocate
  // without bound
  const long cap = static_cast<long>(std::min<std::size_t>(f.max_bytes / 2 + 1, 1000000000));
  const long npts = count_attribute(attribute(piece_tag, "NumberOfPoints"), path, "<Piece> NumberOfPoints", 1,
                                    std::min(cap / 3, static_cast<long>(std::numeric_limits<int>::max())));
  const long ncells = count_attribute(attribute(piece_tag, "NumberOfCells"), path, "<Piece> NumberOfCells", 1,
                                      std::min(cap, static_cast<long>(std::numeric_limits<int>::max())));

  const auto pts_arrays = arrays(section(piece, "Points"), path);
  if (pts_arrays.empty()) throw ReadError(path + ": no <Points> array");
  if (pts_arrays[0].components != 3)
    throw ReadError(path + ": <Points> has " + std::to_string(pts_arrays[0].components) +
                    " components, not 3");
  const auto coords = numbers<double>(pts_arrays[0], f);

  std::vector<long long> types, faces, faceoff;
  bool has_faceoff = false;
  read_cell_arrays(piece, f, ncells, types, faces, faceoff, has_faceoff);

  VtuTissue out;
  std::string_view cd_tag;
  const std::string_view cd = section(piece, "CellData", &cd_tag);
  for (const auto& a : arrays(cd, path)) {
    // vectors are not colour fields; strings and bits are not numbers
    if (a.components != 1 || a.name.empty() || !xml_type(a.type).known()) continue;
    auto v = numbers<double>(a, f);
    if (static_cast<long>(v.size()) != ncells)
      throw ReadError(path + ": cell data '" + a.name + "' has " + std::to_string(v.size()) + " values for " +
                      std::to_string(ncells) + " cells");
    out.fields.emplace_back(a.name, std::move(v));
  }
  assemble(out, path, coords, npts, types, faces, has_faceoff ? &faceoff : nullptr);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Legacy .vtk

namespace {

NumType legacy_type(std::string t) {
  for (auto& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (t == "bit") return {};
  if (t == "char" || t == "vtktypeint8" || t == "signed_char") return {1, 'i'};
  if (t == "unsigned_char" || t == "vtktypeuint8") return {1, 'u'};
  if (t == "short" || t == "vtktypeint16") return {2, 'i'};
  if (t == "unsigned_short" || t == "vtktypeuint16") return {2, 'u'};
  if (t == "int" || t == "vtktypeint32") return {4, 'i'};
  if (t == "unsigned_int" || t == "vtktypeuint32") return {4, 'u'};
  if (t == "long" || t == "vtktypeint64" || t == "vtkidtype") return {8, 'i'};
  if (t == "unsigned_long" || t == "vtktypeuint64") return {8, 'u'};
  if (t == "float" || t == "vtktypefloat32") return {4, 'f'};
  if (t == "double" || t == "vtktypefloat64") return {8, 'f'};
  return {};
}

class Legacy {
 public:
  Legacy(std::string path, std::string text) : path_(std::move(path)), s_(std::move(text)) {}

  bool binary = false;

  [[noreturn]] void fail(const std::string& what) const {
    throw ReadError(path_ + ":" + std::to_string(line()) + ": " + what);
  }
  int line() const {
    return 1 + static_cast<int>(std::count(s_.begin(), s_.begin() + std::min(pos_, s_.size()), '\n'));
  }
  bool at_end() {
    skip_space();
    return pos_ >= s_.size();
  }
  std::string line_text() {  // the rest of the current line
    const auto e = s_.find('\n', pos_);
    std::string l = s_.substr(pos_, e == std::string::npos ? std::string::npos : e - pos_);
    pos_ = e == std::string::npos ? s_.size() : e + 1;
    if (!l.empty() && l.back() == '\r') l.pop_back();
    return l;
  }
  std::string word() {
    skip_space();
    if (pos_ >= s_.size()) fail("the file ends early");
    const auto b = pos_;
    while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    return s_.substr(b, pos_ - b);
  }
  std::string keyword() {
    std::string w = word();
    for (auto& c : w) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return w;
  }
  long long count(const std::string& what, long long hi) {
    const std::string w = word();
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(w.c_str(), &end, 10);
    if (end == w.c_str() || *end || errno == ERANGE)
      fail(what + " '" + w.substr(0, 24) + "' is not an integer");
    if (v < 0 || v > hi)
      fail(what + " " + std::to_string(v) + " is out of range [0, " + std::to_string(hi) + "]");
    return v;
  }
  // n values of `type`, ASCII words or (binary) big-endian bytes after the current line.
  template <class T>
  std::vector<T> values(std::size_t n, const std::string& type, const std::string& what) {
    const NumType t = legacy_type(type);
    if (!t.known()) fail(what + " has data type '" + type + "', which cannot be read");
    if (n > s_.size()) fail(what + " declares " + std::to_string(n) + " values, more than the file holds");
    std::vector<T> v;
    v.reserve(n);
    if (binary) {
      // the data starts after the end of the keyword's line
      const auto nl = s_.find('\n', pos_);
      if (nl == std::string::npos) fail(what + ": no data after its line");
      pos_ = nl + 1;
      if (n * t.size > s_.size() - pos_)
        fail(what + ": the file ends inside its " + std::to_string(n) + " binary values");
      for (std::size_t k = 0; k < n; ++k) {
        bool ok = true;
        const T x =
            load_value<T>(reinterpret_cast<const unsigned char*>(s_.data()) + pos_ + k * t.size, t, true, ok);
        if (!ok) fail(what + " value " + std::to_string(k) + " is not an integer in range");
        v.push_back(x);
      }
      pos_ += n * t.size;
      return v;
    }
    for (std::size_t k = 0; k < n; ++k) {
      const std::string w = word();
      char* end = nullptr;
      errno = 0;
      if constexpr (std::is_floating_point_v<T>) {
        const double x = std::strtod(w.c_str(), &end);
        if (end == w.c_str() || *end) fail(what + " holds a non-number '" + w.substr(0, 24) + "'");
        v.push_back(x);
      } else {
        const long long x = std::strtoll(w.c_str(), &end, 10);
        if (end == w.c_str() || *end || errno == ERANGE)
          fail(what + " holds a non-integer '" + w.substr(0, 24) + "'");
        v.push_back(x);
      }
    }
    return v;
  }
  // Whether the line after the current one starts (after blanks) with `w`.
  bool next_line_starts(const std::string& w) const {
    auto p = s_.find('\n', pos_);
    if (p == std::string::npos) return false;
    ++p;
    while (p < s_.size() && (s_[p] == ' ' || s_[p] == '\t')) ++p;
    return s_.compare(p, w.size(), w) == 0;
  }
  // VTK >= 9 writes METADATA after an array: INFORMATION / COMPONENT_NAMES blocks up to a blank line.
  void skip_metadata() {
    const auto save = pos_;
    skip_space();
    if (s_.compare(pos_, 8, "METADATA") != 0) {
      pos_ = save;
      return;
    }
    line_text();
    while (pos_ < s_.size()) {
      const std::string l = line_text();
      if (l.find_first_not_of(" \t\r") == std::string::npos) break;
    }
  }

 private:
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  std::string path_, s_;
  std::size_t pos_ = 0;
};

}  // namespace

namespace {

constexpr long long kLegacyBig = std::numeric_limits<int>::max();

// What the legacy reader collects: points, cells (cell j: conn[offsets[j], offsets[j+1])), types.
struct LegacyGrid {
  long long npts = -1, ncells = -1;
  std::vector<double> coords;
  std::vector<long long> cell_offsets, cell_conn, types;
  bool have_cells = false;
  VtuTissue out;
};

void read_legacy_header(Legacy& L, const std::string& path) {
  const std::string magic = L.line_text();
  if (magic.rfind("# vtk DataFile", 0) != 0)
    throw ReadError(path + ": not a legacy VTK file (no '# vtk DataFile' line)");
  L.line_text();  // title
  const std::string enc = L.keyword();
  if (enc == "BINARY")
    L.binary = true;
  else if (enc != "ASCII")
    L.fail("expected ASCII or BINARY, found '" + enc.substr(0, 24) + "'");
  if (L.keyword() != "DATASET") L.fail("expected DATASET");
  const std::string ds = L.keyword();
  if (ds != "UNSTRUCTURED_GRID")
    L.fail("DATASET " + ds + " is not UNSTRUCTURED_GRID (a tissue is a grid of polyhedra)");
}

// SCALARS name type [components] LOOKUP_TABLE name, then n x components values.
void read_legacy_scalars(Legacy& L, long long n, bool keep, VtuTissue& out) {
  const std::string name = L.word(), type = L.word();
  // an optional component count, then LOOKUP_TABLE name
  std::string next = L.word();
  long long nc = 1;
  if (std::isdigit(static_cast<unsigned char>(next[0]))) {
    nc = std::strtoll(next.c_str(), nullptr, 10);
    if (nc < 1 || nc > 4) L.fail("SCALARS " + name + " has " + next + " components (1 to 4)");
    next = L.word();
  }
  std::transform(next.begin(), next.end(), next.begin(), [](char c) { return std::toupper(c); });
  if (next != "LOOKUP_TABLE") L.fail("SCALARS " + name + ": expected LOOKUP_TABLE, found '" + next + "'");
  L.word();  // its name
  auto v = L.values<double>(static_cast<std::size_t>(n * nc), type, "SCALARS " + name);
  if (keep && nc == 1) out.fields.emplace_back(name, std::move(v));
  L.skip_metadata();
}

// FIELD name count, then its arrays; `keep` stores the one-component arrays of n tuples (a null
// `out`: dataset field data such as TimeValue, read and dropped).
void read_legacy_field(Legacy& L, long long n, bool keep, VtuTissue* out) {
  L.word();  // the field's name
  const long long na = L.count("FIELD array count", 100000);
  for (long long a = 0; a < na; ++a) {
    const std::string name = L.word();
    const long long nc = L.count("array " + name + " components", 1 << 20);
    const long long nt = L.count("array " + name + " tuples", kLegacyBig);
    const std::string type = L.word();
    auto v = L.values<double>(static_cast<std::size_t>(nc * nt), type, "FIELD array " + name);
    if (out && keep && nc == 1 && nt == n) out->fields.emplace_back(name, std::move(v));
    L.skip_metadata();
  }
}

// An attribute section (CELL_DATA / POINT_DATA) of n tuples: `keep` stores one-component arrays.
void read_legacy_attributes(Legacy& L, LegacyGrid& G, long long n, bool keep) {
  while (!L.at_end()) {
    const std::string k = L.keyword();
    if (k == "CELL_DATA" || k == "POINT_DATA") {
      const long long m = L.count(k, kLegacyBig);
      const bool cells = k == "CELL_DATA";
      if (cells && m != G.ncells)
        L.fail("CELL_DATA " + std::to_string(m) + " for " + std::to_string(G.ncells) + " cells");
      if (!cells && m != G.npts)
        L.fail("POINT_DATA " + std::to_string(m) + " for " + std::to_string(G.npts) + " points");
      n = m;
      keep = cells;
      continue;
    }
    if (k == "SCALARS") {
      read_legacy_scalars(L, n, keep, G.out);
    } else if (k == "VECTORS" || k == "NORMALS") {
      const std::string name = L.word(), type = L.word();
      L.values<double>(static_cast<std::size_t>(3 * n), type, k + " " + name);
      L.skip_metadata();
    } else if (k == "TENSORS") {
      const std::string name = L.word(), type = L.word();
      L.values<double>(static_cast<std::size_t>(9 * n), type, k + " " + name);
      L.skip_metadata();
    } else if (k == "FIELD") {
      read_legacy_field(L, n, keep, &G.out);
    } else if (k == "METADATA") {
      L.fail("METADATA in an unexpected place");
    } else {
      L.fail("attribute '" + k.substr(0, 24) +
             "' cannot be read (SCALARS, VECTORS, NORMALS, TENSORS and FIELD can)");
    }
  }
}

// CELLS: version 5.1 (CELLS n+1 m, OFFSETS type ..., CONNECTIVITY type ...) or up to 4.2 (CELLS n
// size, then per cell its count and ids).
void read_legacy_cells(Legacy& L, LegacyGrid& G) {
  const long long a = L.count("CELLS", kLegacyBig), b = L.count("CELLS size", kLegacyBig);
  if (L.next_line_starts("OFFSETS")) {
    L.keyword();
    if (a < 1) L.fail("CELLS " + std::to_string(a) + " offsets (at least 1)");
    G.cell_offsets = L.values<long long>(static_cast<std::size_t>(a), L.word(), "OFFSETS");
    if (L.keyword() != "CONNECTIVITY") L.fail("expected CONNECTIVITY after OFFSETS");
    G.cell_conn = L.values<long long>(static_cast<std::size_t>(b), L.word(), "CONNECTIVITY");
    G.ncells = a - 1;
    for (long long j = 0; j <= G.ncells; ++j)
      if (G.cell_offsets[j] < (j ? G.cell_offsets[j - 1] : 0) || G.cell_offsets[j] > b)
        L.fail("OFFSETS entry " + std::to_string(j) + " = " + std::to_string(G.cell_offsets[j]) +
               " is out of order");
    if (G.cell_offsets[0] != 0 || G.cell_offsets[G.ncells] != b) L.fail("OFFSETS do not span CONNECTIVITY");
  } else {
    G.ncells = a;
    auto flat = L.values<long long>(static_cast<std::size_t>(b), "int", "CELLS");
    std::size_t p = 0;
    G.cell_offsets.push_back(0);
    for (long long j = 0; j < G.ncells; ++j) {
      if (p >= flat.size() || flat[p] < 0 || static_cast<std::size_t>(flat[p]) > flat.size() - p - 1)
        L.fail("CELLS: cell " + std::to_string(j) + " runs past the declared size " + std::to_string(b));
      G.cell_conn.insert(G.cell_conn.end(), flat.begin() + p + 1, flat.begin() + p + 1 + flat[p]);
      p += 1 + flat[p];
      G.cell_offsets.push_back(static_cast<long long>(G.cell_conn.size()));
    }
    if (p != flat.size())
      L.fail("CELLS: " + std::to_string(flat.size() - p) + " numbers after the last cell");
  }
  G.have_cells = true;
  L.skip_metadata();
}

// One top-level keyword of the dataset.
void read_legacy_section(Legacy& L, LegacyGrid& G, const std::string& k) {
  if (k == "POINTS") {
    G.npts = L.count("POINTS", kLegacyBig);
    const std::string type = L.word();
    G.coords = L.values<double>(static_cast<std::size_t>(3 * G.npts), type, "POINTS");
    L.skip_metadata();
  } else if (k == "CELLS") {
    read_legacy_cells(L, G);
  } else if (k == "CELL_TYPES") {
    const long long n = L.count("CELL_TYPES", kLegacyBig);
    G.types = L.values<long long>(static_cast<std::size_t>(n), "int", "CELL_TYPES");
  } else if (k == "CELL_DATA" || k == "POINT_DATA") {
    if (!G.have_cells || G.npts < 0) L.fail(k + " before POINTS and CELLS");
    const long long n = L.count(k, kLegacyBig);
    if (k == "CELL_DATA" && n != G.ncells)
      L.fail("CELL_DATA " + std::to_string(n) + " for " + std::to_string(G.ncells) + " cells");
    if (k == "POINT_DATA" && n != G.npts)
      L.fail("POINT_DATA " + std::to_string(n) + " for " + std::to_string(G.npts) + " points");
    read_legacy_attributes(L, G, n, k == "CELL_DATA");
  } else if (k == "FIELD") {  // dataset field data (e.g. TimeValue): read and dropped
    read_legacy_field(L, 0, false, nullptr);
  } else {
    L.fail("unexpected keyword '" + k.substr(0, 24) + "'");
  }
}

}  // namespace

VtuTissue read_vtk_legacy(const std::string& path) {
  Legacy L(path, slurp_file(path));
  read_legacy_header(L, path);
  LegacyGrid G;
  while (!L.at_end()) read_legacy_section(L, G, L.keyword());
  if (G.npts < 1) throw InvalidInput(path + ": no POINTS");
  if (!G.have_cells || G.ncells < 1) throw InvalidInput(path + ": no CELLS");
  if (static_cast<long long>(G.types.size()) != G.ncells)
    throw ReadError(path + ": CELL_TYPES has " + std::to_string(G.types.size()) + " entries for " +
                    std::to_string(G.ncells) + " cells");
  // a polyhedron's connectivity in the legacy format is its face stream
  std::vector<long long> faces(G.cell_conn.begin(), G.cell_conn.end());
  std::vector<long long> faceoff(G.cell_offsets.begin() + 1, G.cell_offsets.end());
  for (auto& [name, v] : G.out.fields)
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw InvalidInput(path + ": array '" + name + "' value " + std::to_string(k) + " is not finite");
  assemble(G.out, path, G.coords, G.npts, G.types, faces, &faceoff);
  return std::move(G.out);
}

bool is_vtk_path(const std::string& path) {
  if (path.size() < 4) return false;
  std::string e = path.substr(path.size() - 4);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ".vtu" || e == ".vtk";
}

VtuTissue read_vtk_any(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError("cannot open '" + path + "'");
  char head[14] = {};
  in.read(head, sizeof head);
  if (std::string_view(head, static_cast<std::size_t>(in.gcount())) == "# vtk DataFile")
    return read_vtk_legacy(path);
  std::string e = path.substr(path.size() >= 4 ? path.size() - 4 : 0);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (e == ".vtk") {  // legacy by its name; XML only when it says so
    char more[4096] = {};
    in.read(more, sizeof more);
    if (std::string_view(more, static_cast<std::size_t>(in.gcount())).find("<VTKFile") ==
        std::string_view::npos)
      throw ReadError(path + ": not a VTK file (no '# vtk DataFile' first line, no <VTKFile> element)");
  }
  return read_vtu(path);
}

}  // namespace tv

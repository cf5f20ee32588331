// The documentation against the code, so that neither can drift without a failing test:
//  - every scene key that docs/*.md names (`section.key` in backticks, keys in ```toml blocks,
//    quoted "section.key" overrides) exists in the scene schema;
//  - docs/model.md's parameter tables list every schema key with the schema's default and tag;
//  - every repository path that docs/*.md names in backticks exists;
//  - docs/outputs.md lists exactly the columns, keys, arrays and files a run writes;
//  - `run --keys` explains every tag it prints; `--version` prints the project version and commit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "src/run/run.h"
#include "src/scene/scene.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;

namespace {

const fs::path kSource = TV_SOURCE_DIR;

using tv::test::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Runs a shell command; returns its stdout and sets rc to its exit status.
std::string capture(const std::string& cmd, int& rc) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    rc = -1;
    return out;
  }
  std::array<char, 4096> buf{};
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
  const int st = ::pclose(p);
  rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

std::vector<fs::path> doc_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kSource / "docs"))
    if (e.path().extension() == ".md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// ---- the schema, read from schema_reference() (the text `run --keys` prints) ----
struct KeyInfo {
  std::string def;      // default as text ("" = unset)
  std::string tag;      // "T", "P", "T,P" or "" (from the trailing [..] of the meaning)
  std::string choices;  // "a|b|c" for keys with a fixed set of values, else ""
};

std::map<std::string, KeyInfo> schema() {
  std::map<std::string, KeyInfo> keys;
  std::string section;
  const std::regex head(R"(^\[([a-z_.]+)\]$)"), key(R"(^  ([A-Za-z_][A-Za-z0-9_]*) = (\S+)(.*)$)"),
      tag(R"(\[([A-Z](?:,[A-Z])*)\]\s*$)"), choices(R"(^\s+\(([^()\s]*\|[^()\s]*)\))");
  for (const auto& l : lines_of(tv::scene::schema_reference())) {
    std::smatch m;
    if (std::regex_match(l, m, head))
      section = m[1];
    else if (std::regex_match(l, m, key)) {
      KeyInfo k;
      k.def = m[2] == "(unset)" ? "" : std::string(m[2]);
      const std::string rest = m[3];
      std::smatch t;
      if (std::regex_search(rest, t, tag)) k.tag = t[1];
      if (std::regex_search(rest, t, choices)) k.choices = t[1];
      keys[section + "." + std::string(m[1])] = k;
    }
  }
  return keys;
}

std::set<std::string> schema_sections() {
  std::set<std::string> s;
  for (const auto& [k, v] : schema()) s.insert(k.substr(0, k.rfind('.')));
  return s;
}

// ---- scene keys named in a markdown text ----
struct Named {
  int line;
  std::string key;
  std::string value = {};  // a value given with it (`key = "value"`), else ""
};

// `section.key` at the start of a code span, after `--set ` or after a quote; a section name
// itself (`output.frames`) and file names (`mechanics.h`, `turing.md`) are not keys.
void keys_in_span(const std::string& span, int line, const std::set<std::string>& sections,
                  std::vector<Named>& out) {
  static const std::regex re(
      R"((?:^|--set\s+|["'])((?:output\.frames|run|tissue|mechanics|turing|growth|division|reconnection|output)\.([A-Za-z_][A-Za-z0-9_]*))(?=$|[\s="'.,;:)]))");
  static const std::set<std::string> extensions{"h",   "cpp", "md",  "toml", "csv", "json", "py", "sh",
                                                "vtu", "pvd", "tvc", "png",  "obj", "mp4",  "txt"};
  for (auto it = std::sregex_iterator(span.begin(), span.end(), re); it != std::sregex_iterator(); ++it) {
    const std::string full = (*it)[1], key = (*it)[2];
    if (sections.count(full) || extensions.count(key)) continue;
    // "output.frames.size" is matched as output.frames + size (the longer section first)
    static const std::regex value(R"re(^\s*=\s*"?([A-Za-z0-9_.-]+))re");
    std::smatch v;
    const std::string after = span.substr(static_cast<std::size_t>(it->position(1) + it->length(1)));
    out.push_back({line, full, std::regex_search(after, v, value) ? std::string(v[1]) : std::string()});
  }
}

std::vector<Named> keys_named_in(const std::string& text, const std::set<std::string>& sections) {
  std::vector<Named> out;
  const auto ls = lines_of(text);
  bool in_fence = false, toml_fence = false;
  std::string section;  // current [section] inside a ```toml block ("" = not a scene section)
  const std::regex head(R"(^\s*\[\[?([A-Za-z_.]+)\]\]?\s*(#.*)?$)"),
      plain(R"re(^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(?:"([^"]*)")?)re"),
      quoted(R"re(^\s*"([^"]+)"\s*(=.*)$)re"), span(R"(`([^`]+)`)");
  for (int i = 0; i < static_cast<int>(ls.size()); ++i) {
    const std::string& l = ls[i];
    const int line = i + 1;
    if (l.rfind("```", 0) == 0) {
      in_fence = !in_fence;
      toml_fence = in_fence && l.find("toml") != std::string::npos;
      section.clear();
      continue;
    }
    if (in_fence) {
      if (!toml_fence) continue;
      std::smatch m;
      if (std::regex_match(l, m, head)) {
        const std::string s = m[1];
        section = sections.count(s) ? s : (s == "stage" ? "stage" : "");
      } else if (std::regex_search(l, m, quoted)) {
        keys_in_span(std::string(m[1]) + " " + std::string(m[2]), line, sections, out);  // stage.set, sweeps
      } else if (std::regex_search(l, m, plain) && !section.empty()) {
        const std::string k = m[1];
        if (section == "stage") {
          if (k != "t" && k != "actions") out.push_back({line, "stage." + k});
        } else {
          out.push_back({line, section + "." + k, m[2]});
        }
      }
      continue;
    }
    for (auto it = std::sregex_iterator(l.begin(), l.end(), span); it != std::sregex_iterator(); ++it)
      keys_in_span((*it)[1], line, sections, out);
  }
  return out;
}

// Why a named key is wrong ("" when it is right): not in the schema, or a value outside its choices.
std::string problem(const Named& n, const std::map<std::string, KeyInfo>& keys) {
  auto it = keys.find(n.key);
  if (it == keys.end()) return "the scene schema (src/scene/scene.cpp) has no key `" + n.key + "`";
  const std::string& c = it->second.choices;
  if (!n.value.empty() && !c.empty() && ("|" + c + "|").find("|" + n.value + "|") == std::string::npos)
    return "`" + n.key + "` cannot be \"" + n.value + "\" (choices: " + c + ")";
  return "";
}

std::vector<std::string> unknown_keys(const std::string& text) {
  const auto keys = schema();
  std::vector<std::string> bad;
  for (const auto& n : keys_named_in(text, schema_sections()))
    if (!problem(n, keys).empty()) bad.push_back(n.key);
  return bad;
}

// Table rows of docs/model.md: `section.key` in the first cell -> the row's cells.
std::map<std::string, std::vector<std::string>> model_rows() {
  std::map<std::string, std::vector<std::string>> rows;
  const std::regex first(R"(^\|\s*`([A-Za-z_.]+)`\s*\|)");
  for (const auto& l : lines_of(slurp(kSource / "docs/model.md"))) {
    std::smatch m;
    if (!std::regex_search(l, m, first)) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < l.size(); ++i) {
      if (l[i] == '|' && l[i - 1] != '\\') {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += l[i];
      }
    }
    for (auto& c : cells) {
      c.erase(0, c.find_first_not_of(' '));
      c.erase(c.find_last_not_of(' ') + 1);
    }
    if (cells.size() >= 7 && !rows.count(m[1])) rows[m[1]] = cells;  // the parameter tables (7 columns)
  }
  return rows;
}

// A default as written in the docs ("10⁻⁹", "`\"run\"`", "4/3 (1.3333333333333333)", "unset")
// in the schema's text form, for comparison.
std::string normalise_default(std::string s) {
  auto erase_all = [&](const std::string& what) {
    for (std::size_t p; (p = s.find(what)) != std::string::npos;) s.erase(p, what.size());
  };
  erase_all("`");
  erase_all("\"");
  if (const auto a = s.find('('), b = s.find(')'); a != std::string::npos && b != std::string::npos && b > a)
    s = s.substr(a + 1, b - a - 1);
  if (s == "unset") return "";
  static const std::map<std::string, char> sup{{"⁰", '0'}, {"¹", '1'}, {"²", '2'}, {"³", '3'}, {"⁴", '4'},
                                               {"⁵", '5'}, {"⁶", '6'}, {"⁷", '7'}, {"⁸", '8'}, {"⁹", '9'}};
  if (s.rfind("10⁻", 0) == 0 || s.rfind("10", 0) == 0) {
    std::string rest = s.substr(2), exp;
    bool neg = false;
    if (rest.rfind("⁻", 0) == 0) {
      neg = true;
      rest = rest.substr(std::string("⁻").size());
    }
    for (std::size_t i = 0; i < rest.size();) {
      bool hit = false;
      for (const auto& [u, d] : sup)
        if (rest.compare(i, u.size(), u) == 0) {
          exp += d;
          i += u.size();
          hit = true;
          break;
        }
      if (!hit) {
        exp.clear();
        break;
      }
    }
    if (!exp.empty()) return std::string("1e") + (neg ? "-" : "") + exp;
  }
  return s;
}

bool same_default(const std::string& doc, const std::string& code) {
  const std::string d = normalise_default(doc);
  char *e1 = nullptr, *e2 = nullptr;
  const double a = std::strtod(d.c_str(), &e1), b = std::strtod(code.c_str(), &e2);
  if (!d.empty() && !code.empty() && *e1 == 0 && *e2 == 0) return a == b;
  return d == code;
}

}  // namespace

// The extractor itself: a wrong key is found, and neither file names nor section names are taken
// for keys (otherwise the tests below could pass by finding nothing, or fail on prose).
TEST(Docs, KeyExtractorFindsWrongKeysAndOnlyKeys) {
  const std::string text =
      "Use `turing.schnakenberg_q` and `--set turing.chi=0.1`, see `mechanics.h`, `turing.md`,\n"
      "`src/run/run.cpp`, `output.frames` and `output.frames.size`; `tissue.v_eq = \"keep\"`, `turing.model "
      "= \"fitzhugh\"`.\n"
      "```toml\n[turing]\ninit_mean = 1\nchi = 0.2\n[grid]\n\"growth.bogus\" = [1]\nfoo = 2\n[[stage]]\nt = "
      "1\n"
      "[stage.set]\n\"turing.gamma\" = 2\n```\n";
  std::vector<std::string> named;
  for (const auto& n : keys_named_in(text, schema_sections())) named.push_back(n.key);
  const std::vector<std::string> want{
      "turing.schnakenberg_q", "turing.chi", "output.frames.size", "tissue.v_eq", "turing.model",
      "turing.init_mean",      "turing.chi", "growth.bogus",       "turing.gamma"};
  EXPECT_EQ(named, want);
  EXPECT_EQ(unknown_keys(text), (std::vector<std::string>{"turing.schnakenberg_q", "turing.model",
                                                          "turing.init_mean", "growth.bogus"}));
  EXPECT_EQ(normalise_default("10⁻⁹"), "1e-9");
  EXPECT_EQ(normalise_default("`\"gierer-meinhardt\"`"), "gierer-meinhardt");
  EXPECT_TRUE(same_default("4/3 (1.3333333333333333)", "1.3333333333333333"));
  EXPECT_FALSE(same_default("0.05", "0.5"));
}

TEST(Docs, EveryKeyTheDocsNameExists) {
  const auto keys = schema();
  ASSERT_GT(keys.size(), 40u) << "schema_reference() changed its format; update schema() in this test";
  std::size_t named_total = 0;
  for (const auto& doc : doc_files()) {
    const auto named = keys_named_in(slurp(doc), schema_sections());
    named_total += named.size();
    for (const auto& n : named)
      if (const std::string p = problem(n, keys); !p.empty())
        ADD_FAILURE() << doc.lexically_relative(kSource).string() << ":" << n.line << ": " << p;
  }
  EXPECT_GE(named_total, keys.size());  // docs/model.md alone names every key
}

TEST(Docs, ModelMdListsEverySchemaKeyWithItsDefaultAndTag) {
  const auto keys = schema();
  const auto rows = model_rows();
  for (const auto& [key, info] : keys) {
    auto it = rows.find(key);
    if (it == rows.end()) {
      ADD_FAILURE() << "docs/model.md §7 has no table row for the scene key `" << key << "` (default "
                    << info.def << ")";
      continue;
    }
    const auto& cells = it->second;  // key, symbol, unit, default, range, tag, meaning
    EXPECT_TRUE(same_default(cells[3], info.def))
        << "docs/model.md: `" << key << "` default '" << cells[3] << "', schema '" << info.def << "'";
    std::string tag = cells[5];
    tag.erase(std::remove_if(tag.begin(), tag.end(), [](char c) { return c == '[' || c == ']' || c == ' '; }),
              tag.end());
    EXPECT_EQ(tag, info.tag) << "docs/model.md: `" << key << "` tag differs from the schema's (run --keys)";
  }
  for (const auto& [key, cells] : rows)
    if (!keys.count(key)) ADD_FAILURE() << "docs/model.md has a row for `" << key << "`, not a scene key";
}

TEST(Docs, RepositoryPathsTheDocsNameExist) {
  const std::regex span(R"(`([^`\s]+)`)"),
      path(R"(^(?:docs|src|geometry|render|tests|scripts|figures|meshes|cmake)/[A-Za-z0-9_./-]+$)");
  int checked = 0;
  for (const auto& doc : doc_files()) {
    const auto ls = lines_of(slurp(doc));
    for (int i = 0; i < static_cast<int>(ls.size()); ++i)
      for (auto it = std::sregex_iterator(ls[i].begin(), ls[i].end(), span); it != std::sregex_iterator();
           ++it) {
        const std::string p = (*it)[1];
        if (!std::regex_match(p, path) || p.find("NNNN") != std::string::npos) continue;
        ++checked;
        EXPECT_TRUE(fs::exists(kSource / p)) << doc.lexically_relative(kSource).string() << ":" << i + 1
                                             << ": names `" << p << "`, which does not exist";
      }
  }
  EXPECT_GT(checked, 10);
}

namespace {

// docs/outputs.md: per "## `file`" section, the names in the first column of its tables.
std::map<std::string, std::vector<std::string>> outputs_md_tables() {
  std::map<std::string, std::vector<std::string>> t;
  std::string section;
  const std::regex head(R"(^## `([^`]+)`)"), row(R"(^\|\s*`([^`]+)`\s*\|)");
  for (const auto& l : lines_of(slurp(kSource / "docs/outputs.md"))) {
    std::smatch m;
    if (std::regex_search(l, m, head))
      section = m[1];
    else if (l.rfind("## ", 0) == 0)
      section.clear();
    else if (!section.empty() && std::regex_search(l, m, row))
      t[section].push_back(m[1]);
  }
  return t;
}

// Names with <S> expanded for the species. `grouped`: consecutive <S> rows repeat per species as a
// block (series.csv: conc_A_mean, conc_A_min, …, conc_I_mean, …); otherwise each row expands on
// its own (cells: m_A, m_I, conc_A, conc_I).
std::vector<std::string> expand(const std::vector<std::string>& names,
                                const std::vector<std::string>& species, bool grouped) {
  std::vector<std::string> out;
  auto sub = [](const std::string& n, const std::string& s) {
    const auto p = n.find("<S>");
    return n.substr(0, p) + s + n.substr(p + 3);
  };
  for (std::size_t i = 0; i < names.size();) {
    if (names[i].find("<S>") == std::string::npos) {
      out.push_back(names[i++]);
      continue;
    }
    std::size_t e = i + 1;
    if (grouped)
      while (e < names.size() && names[e].find("<S>") != std::string::npos) ++e;
    for (const auto& s : species)
      for (std::size_t k = i; k < e; ++k) out.push_back(sub(names[k], s));
    i = e;
  }
  return out;
}

// The file names docs/outputs.md gives a "## `file`" section to.
std::vector<std::string> outputs_md_sections() {
  std::vector<std::string> out;
  const std::regex head(R"(^## `([^`]+)`)");
  for (const auto& l : lines_of(slurp(kSource / "docs/outputs.md"))) {
    std::smatch m;
    if (std::regex_search(l, m, head)) out.push_back(m[1]);
  }
  return out;
}

std::vector<std::string> csv_header(const fs::path& p) {
  std::ifstream f(p);
  std::string l;
  std::getline(f, l);
  std::vector<std::string> out;
  std::stringstream s(l);
  for (std::string c; std::getline(s, c, ',');) out.push_back(c);
  return out;
}

}  // namespace

// A small run with every module and every output switched on; its files against docs/outputs.md.
TEST(Docs, OutputsMdMatchesWhatARunWrites) {
  const fs::path dir = fs::temp_directory_path() / ("tv_test_docs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  tv::scene::Scene sc = tv::scene::Scene::parse(R"(
[run]
t_end = 0.02
[tissue]
kind = "block"
cells = 4
[mechanics]
[turing]
integrator = "imex"
[growth]
mode = "constant"
tau_cycle = 0.05
[division]
[reconnection]
interval = 0.01
[output]
every = 0.01
[output.frames]
size = "64x48"
)",
                                                "docs_test.toml");
  tv::RunOptions o;
  o.out_dir = dir.string();
  o.quiet = true;
  o.scene_text = sc.resolved_toml();
  o.version = "0.0.0 (commit docs-test)";  // what the CLI passes (its --version text)
  ASSERT_EQ(tv::run_scene(sc, o).exit_code, 0);

  const auto doc = outputs_md_tables();
  const std::vector<std::string> species{"A", "I"};
  EXPECT_EQ(csv_header(dir / "series.csv"), expand(doc.at("series.csv"), species, true))
      << "series.csv's columns (src/run/run.cpp) and docs/outputs.md's table differ";
  EXPECT_EQ(csv_header(dir / "cells_0000.csv"), expand(doc.at("cells_NNNN.csv"), species, false));
  EXPECT_EQ(csv_header(dir / "adjacency_0000.csv"), expand(doc.at("adjacency_NNNN.csv"), species, false));

  std::vector<std::string> keys;
  const std::regex key(R"re(^  "([A-Za-z_0-9]+)":)re");
  for (const auto& l : lines_of(slurp(dir / "summary.json"))) {
    std::smatch m;
    if (std::regex_search(l, m, key)) keys.push_back(m[1]);
  }
  EXPECT_EQ(keys, doc.at("summary.json")) << "summary.json's keys and docs/outputs.md's table differ";

  std::vector<std::string> arrays;
  const std::string vtu = slurp(dir / "tissue_0000.vtu");
  const auto cd = vtu.find("<CellData>");
  ASSERT_NE(cd, std::string::npos);
  const std::string cell_data = vtu.substr(cd, vtu.find("</CellData>") - cd);  // not the appended bytes
  const std::regex name(R"re(Name="([^"]+)")re");
  for (auto it = std::sregex_iterator(cell_data.begin(), cell_data.end(), name); it != std::sregex_iterator();
       ++it)
    arrays.push_back((*it)[1]);
  EXPECT_EQ(arrays, expand(doc.at("tissue_NNNN.vtu"), species, true));

  // every file the run wrote has a section of its own in outputs.md (NNNN = the output index)
  std::vector<std::regex> documented;
  for (const auto& file : outputs_md_sections()) {
    documented.emplace_back(std::regex_replace(std::regex_replace(file, std::regex(R"(\.)"), R"(\.)"),
                                               std::regex("NNNN"), "[0-9]{4}"));
  }
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    ++files;
    const std::string rel = e.path().lexically_relative(dir).string();
    bool ok = false;
    for (const auto& r : documented) ok |= std::regex_match(rel, r);
    EXPECT_TRUE(ok) << "the run wrote " << rel << ", which docs/outputs.md has no \"## `…`\" section for";
  }
  EXPECT_GE(files,
            14);  // scene, series, summary, pvd + 3 outputs x (cells, adjacency, vtu, checkpoint, frame)
  fs::remove_all(dir);
}

TEST(Docs, RunKeysExplainsEveryTagItPrints) {
  int rc = 0;
  const std::string out = capture(std::string(TV_BINARY) + " run --keys", rc);
  ASSERT_EQ(rc, 0);
  const auto first_section = out.find("\n[run]");
  ASSERT_NE(first_section, std::string::npos);
  const std::string legend = out.substr(0, first_section), keys = out.substr(first_section);
  std::set<char> used;
  const std::regex tag(R"(\[([A-Z](?:,[A-Z])*)\]\s*$)");
  for (const auto& l : lines_of(keys)) {
    std::smatch m;
    if (std::regex_search(l, m, tag))
      for (char c : std::string(m[1]))
        if (c != ',') used.insert(c);
  }
  EXPECT_TRUE(used.count('T') && used.count('P')) << "the schema no longer tags its defaults?";
  for (char c : used)
    EXPECT_NE(legend.find(std::string("  [") + c + "]  "), std::string::npos)
        << "run --keys prints the tag [" << c << "] without explaining it";
  // and docs/model.md explains the same tags
  const std::string model = slurp(kSource / "docs/model.md");
  for (char c : used) EXPECT_NE(model.find(std::string("| **[") + c + "]** |"), std::string::npos) << c;
}

TEST(Docs, VersionPrintsTheProjectVersionAndTheCommit) {
  std::smatch m;
  const std::string cmake = slurp(kSource / "CMakeLists.txt");
  ASSERT_TRUE(
      std::regex_search(cmake, m, std::regex(R"(project\(turingvertex VERSION ([0-9]+\.[0-9]+\.[0-9]+))")));
  const std::string version = m[1];
  int rc = 0;
  const std::string out = capture(std::string(TV_BINARY) + " --version", rc);
  ASSERT_EQ(rc, 0);
  ASSERT_TRUE(std::regex_match(
      out, m, std::regex(R"(turingvertex ([0-9.]+) \(commit (unknown|[0-9a-f]{40})(-dirty)?\)\n)")))
      << out;
  EXPECT_EQ(m[1], version);
  const std::string commit = m[2];
  // In a git checkout the commit is known, and is a commit of this repository.
  int git_rc = 0;
  const std::string top =
      capture("git -C '" + kSource.string() + "' rev-parse --show-toplevel 2>/dev/null", git_rc);
  if (git_rc == 0 && fs::equivalent(fs::path(top.substr(0, top.find('\n'))), kSource)) {
    ASSERT_NE(commit, "unknown");
    capture("git -C '" + kSource.string() + "' cat-file -e " + commit + "^{commit} 2>/dev/null", git_rc);
    EXPECT_EQ(git_rc, 0) << commit << " is not a commit of " << kSource;
  }
  // the top-level help names the option
  const std::string help = capture(std::string(TV_BINARY) + " --help", rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(help.find("--version"), std::string::npos);
}

// Scenes: a TOML file whose sections switch modules on. The schema below is the single list of
// every key with its type, default (docs/model.md's values) and range; unknown keys, wrong types and
// out-of-range values are errors naming the key and the file line.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "src/param_table.h"

namespace tv::scene {

using Value = param::Value;  // one typed value of a scene key (src/param_table.h)

struct Stage {
  double t = 0;                                 // model time at which it acts
  std::vector<std::string> actions;             // "arrest_growth", "randomise", "constant_growth", "activator_growth"
  std::map<std::string, Value> set;             // "section.key" -> value
  int line = 0;
};

class Scene {
 public:
  // Parses TOML text from `source` (a path, for messages). `overrides` are "section.key=value".
  // Throws tv::ReadError for unparsable TOML (with line), tv::InvalidInput for bad keys/values.
  static Scene parse(const std::string& text, const std::string& source,
                     const std::vector<std::string>& overrides = {});
  static Scene load(const std::string& path, const std::vector<std::string>& overrides = {});
  // The built-in default scene (the README's main command): Fig 3a's sheet pattern, small.
  static std::string default_text();

  bool has(const std::string& section) const { return sections_.count(section) > 0; }
  // Whether a key is set (given, or filled by a default); optional keys without a default may not be.
  bool has_key(const std::string& section, const std::string& key) const {
    const auto s = sections_.find(section);
    return s != sections_.end() && s->second.count(key) > 0;
  }
  double real(const std::string& section, const std::string& key) const;
  long integer(const std::string& section, const std::string& key) const;
  const std::string& text(const std::string& section, const std::string& key) const;
  bool boolean(const std::string& section, const std::string& key) const;
  const Value& value(const std::string& section, const std::string& key) const;
  // Every key a present section holds (given or defaulted); empty for an absent section.
  const std::map<std::string, Value>& section(const std::string& name) const;
  const std::vector<Stage>& stages() const { return stages_; }
  const std::string& source() const { return source_; }

  // Sets one key (already validated by the caller).
  void set(const std::string& section, const std::string& key, const Value& v) { sections_[section][key] = v; }
  // Applies one stage's `set` entries (validated against the schema at parse time).
  void apply(const Stage& s);
  // The resolved scene (defaults filled in, overrides applied) as TOML text.
  std::string resolved_toml() const;
  // Sections present (switched on), in schema order.
  std::vector<std::string> sections() const;

 private:
  std::string source_;
  std::map<std::string, std::map<std::string, Value>> sections_;
  std::vector<Stage> stages_;
};

// Human-readable list of every section and key with default, range and meaning.
std::string schema_reference();

}  // namespace tv::scene

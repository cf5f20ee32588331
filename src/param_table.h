// One parameter table per module: each scene key declared once, with its type, range, unit,
// one-line doc and choices, bound to its field of the module's Params (whose default member
// initialisers are the defaults). The scene schema (src/scene/scene.cpp), `run --keys`, the
// scene -> Params copy (src/scene/module_params.cpp) and the modules' validate() all read it.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "geometry/types.h"

namespace tv::param {

// One typed value of a scene key.
struct Value {
  enum Kind { Real, Integer, Text, Boolean } kind = Real;
  double real = 0;
  long integer = 0;
  std::string text;
  bool boolean = false;
};

// A numeric range: [lo, hi], or (lo, hi] with open_lo (e.g. positive() = "> 0").
struct Range {
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  bool open_lo = false;
  bool contains(double v) const { return std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi; }
  std::string text() const {  // "> 0", ">= 1", "in [0, 0.999999]"
    std::ostringstream s;
    if (std::isinf(hi))
      s << (open_lo ? "> " : ">= ") << lo;
    else
      s << "in " << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
    return s.str();
  }
};
inline Range positive() { return {0, std::numeric_limits<double>::infinity(), true}; }
inline Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false}; }
inline Range between(double lo, double hi) { return {lo, hi, false}; }

// A fixed set of names for an enum E, listed by specialising ChoiceNames<E>:
//   static constexpr const char* names[] = {...};   // index = the enum's value
//   static constexpr std::pair<const char*, E> aliases[] = {...};  // older names still accepted
// (an empty alias list: declare `aliases` as an array of one {nullptr, E{}}).
template <class E>
struct ChoiceNames;

// A choice held as its enum: the text is parsed once (on assignment) and the hot path compares
// enums. A name outside the set is kept as "invalid" with its text, for validate() to report.
template <class E>
class Choice {
 public:
  Choice(E e) : v_(e), ok_(true) {}            // NOLINT: implicit, like an enum
  Choice(const char* s) { assign(s); }         // NOLINT
  Choice(const std::string& s) { assign(s); }  // NOLINT
  E get() const { return v_; }
  operator E() const { return v_; }  // NOLINT
  bool valid() const { return ok_; }
  std::string name() const { return ok_ ? ChoiceNames<E>::names[static_cast<int>(v_)] : bad_; }
  static std::vector<std::string> all() {
    return {std::begin(ChoiceNames<E>::names), std::end(ChoiceNames<E>::names)};
  }
  static std::vector<std::string> aliases() {
    std::vector<std::string> a;
    for (const auto& [n, e] : ChoiceNames<E>::aliases)
      if (n) a.emplace_back(n);
    return a;
  }
  friend bool operator==(const Choice& a, const Choice& b) { return a.ok_ == b.ok_ && a.name() == b.name(); }
  friend bool operator==(const Choice& a, E e) { return a.ok_ && a.v_ == e; }
  friend bool operator==(const Choice& a, const char* s) { return a == Choice(s); }
  friend std::ostream& operator<<(std::ostream& o, const Choice& c) { return o << c.name(); }

 private:
  void assign(const std::string& s) {
    ok_ = true;
    int i = 0;
    for (const char* n : ChoiceNames<E>::names) {
      if (s == n) {
        v_ = static_cast<E>(i);
        return;
      }
      ++i;
    }
    for (const auto& [n, e] : ChoiceNames<E>::aliases)
      if (n && s == n) {
        v_ = e;
        return;
      }
    ok_ = false;
    bad_ = s;
  }
  E v_{};
  bool ok_ = false;
  std::string bad_;
};

// The shortest text that reads back as exactly x.
inline std::string shortest(double x) {
  char b[32];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(b, sizeof b, "%.*g", prec, x);
    if (std::strtod(b, nullptr) == x) break;
  }
  return b;
}

// One key of a module's table, bound to a field of P.
template <class P>
struct Key {
  std::string name;
  Value::Kind kind = Value::Real;
  Range range;                                   // numbers only
  std::string unit;                              // e.g. "1/T", "" (docs/model.md §7 has the symbols)
  std::string doc;                               // one line; ends with its tag ([T], [P], [E]) if any
  std::vector<std::string> choices;              // text keys with a fixed set
  std::vector<std::string> aliases;              // older names of choices, still accepted
  std::function<std::string(const P&)> get;      // the value as text (the default: get(P{}))
  std::function<void(P&, const Value&)> set;     // from a scene value of this kind
  std::function<std::string(const P&)> problem;  // "" when p's value is valid, else why not

  std::string default_text() const { return get(P{}); }
};

template <class P>
using Table = std::vector<Key<P>>;

template <class P>
Key<P> real(const char* name, double P::*m, Range r, const char* unit, const char* doc) {
  Key<P> k{name, Value::Real, r, unit, doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return shortest(p.*m); };
  k.set = [m](P& p, const Value& v) {
    p.*m = v.kind == Value::Integer ? static_cast<double>(v.integer) : v.real;
  };
  k.problem = [m, r](const P& p) {
    std::ostringstream s;
    if (!r.contains(p.*m)) s << "must be " << r.text();
    return s.str();
  };
  return k;
}

template <class P, class I>  // I = int or long
Key<P> integer(const char* name, I P::*m, Range r, const char* unit, const char* doc) {
  Key<P> k{name, Value::Integer, r, unit, doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return std::to_string(p.*m); };
  k.set = [m](P& p, const Value& v) { p.*m = static_cast<I>(v.integer); };
  k.problem = [m, r](const P& p) {
    return r.contains(static_cast<double>(p.*m)) ? std::string() : "must be " + r.text();
  };
  return k;
}

// A number without a default ("(unset)" in `run --keys`): unset until a scene gives it.
template <class P>
Key<P> optional_real(const char* name, std::optional<double> P::*m, Range r, const char* unit,
                     const char* doc) {
  Key<P> k{name, Value::Real, r, unit, doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return (p.*m) ? shortest(*(p.*m)) : std::string(); };
  k.set = [m](P& p, const Value& v) {
    p.*m = v.kind == Value::Integer ? static_cast<double>(v.integer) : v.real;
  };
  k.problem = [m, r](const P& p) {
    return !(p.*m) || r.contains(*(p.*m)) ? std::string() : "must be " + r.text();
  };
  return k;
}

template <class P>
Key<P> text(const char* name, std::string P::*m, const char* doc) {
  Key<P> k{name, Value::Text, {}, "", doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return p.*m; };
  k.set = [m](P& p, const Value& v) { p.*m = v.text; };
  k.problem = [](const P&) { return std::string(); };
  return k;
}

template <class P>
Key<P> boolean(const char* name, bool P::*m, const char* doc) {
  Key<P> k{name, Value::Boolean, {}, "", doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return std::string(p.*m ? "true" : "false"); };
  k.set = [m](P& p, const Value& v) { p.*m = v.boolean; };
  k.problem = [](const P&) { return std::string(); };
  return k;
}

template <class P, class E>
Key<P> choice(const char* name, Choice<E> P::*m, const char* doc) {
  Key<P> k{name, Value::Text, {}, "", doc, Choice<E>::all(), Choice<E>::aliases(), nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return (p.*m).name(); };
  k.set = [m](P& p, const Value& v) { p.*m = v.text; };
  k.problem = [m](const P& p) {
    if ((p.*m).valid()) return std::string();
    std::string list;
    for (const auto& n : Choice<E>::all()) list += (list.empty() ? "\"" : ", \"") + n + "\"";
    return "must be one of " + list + " (got \"" + (p.*m).name() + "\")";
  };
  return k;
}

// A text key with a fixed set of names held as text (for modules whose code still compares the
// names; an enum Choice is preferred).
template <class P>
Key<P> text_choice(const char* name, std::string P::*m, std::vector<std::string> names, const char* doc) {
  Key<P> k{name, Value::Text, {}, "", doc, names, {}, nullptr, nullptr, nullptr};
  k.get = [m](const P& p) { return p.*m; };
  k.set = [m](P& p, const Value& v) { p.*m = v.text; };
  k.problem = [m, names](const P& p) {
    std::string list;
    for (const auto& n : names) {
      if (p.*m == n) return std::string();
      list += (list.empty() ? "\"" : ", \"") + n + "\"";
    }
    return "must be one of " + list + " (got \"" + p.*m + "\")";
  };
  return k;
}

// Throws tv::InvalidInput "<section>.<key> <problem> (got v)" for the first invalid field.
template <class P>
void check(const Table<P>& t, const P& p, const std::string& section) {
  for (const auto& k : t) {
    const std::string why = k.problem(p);
    if (why.empty()) continue;
    std::string got = k.choices.empty() ? " (got " + k.get(p) + ")" : "";
    throw InvalidInput(section + "." + k.name + " " + why + got);
  }
}

}  // namespace tv::param

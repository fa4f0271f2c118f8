// Settings tables: each setting written once, as a line of a table bound to a field of a plain
// config struct (key, help, validation, older flag names). The table drives the TOML reader,
// the command-line flags and their help, the resolved config.toml and the checkpoint's copy of
// it; the struct's default member values are the defaults.
//
//   static const SettingsTable<MyConfig> table = SettingsTable<MyConfig>()
//       .Add("gamma", &MyConfig::gamma, "discount", InRange(0.0, 1.0))
//       .Implies("variant", "v-network", {{"reward_scale", 2.0}});
//   std::unique_ptr<Settings> s = table.Make();   // type-erased, for the engine
//   const MyConfig& c = SettingsOf<MyConfig>(*s);  // typed, for the learner
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace bsac::algo {

// A value as TOML types it. Integers are int64 (an unsigned field refuses negatives).
using SettingValue = std::variant<bool, int64_t, double, std::string>;
enum class SettingType { kBool, kInt, kFloat, kString };
std::string ToString(SettingType type);  // "bool", "int", "float", "string"

struct SettingDesc {
  std::string key;                   // TOML key; its flag is --key with '_' written '-'
  SettingType type = SettingType::kString;
  std::string help;
  std::vector<std::string> aliases;  // further flag names, e.g. "--replay"
  std::vector<std::string> choices;  // the allowed strings (empty: any)
};

// `--key` with underscores as dashes.
std::string FlagOf(const std::string& key);
// TOML text of a value: floats in their shortest exact form (0.0003, 0.99, 1.0), strings quoted.
std::string FormatSetting(const SettingValue& value);
// A value of `type` from flag text; throws std::invalid_argument starting with `where`.
SettingValue ParseSetting(SettingType type, const std::string& text, const std::string& where);

// The settings of one table, type-erased. Tracks which keys were given (by a file or a flag):
// the others take the table's defaults, or what a given setting implies (ResolveImplied).
class Settings {
 public:
  virtual ~Settings() = default;
  virtual std::unique_ptr<Settings> Clone() const = 0;
  virtual const std::vector<SettingDesc>& descs() const = 0;
  virtual SettingValue Get(const std::string& key) const = 0;
  // Sets and marks given. Throws std::invalid_argument starting with `where` for an unknown
  // key, a value of another type, or a string outside the choices.
  virtual void Set(const std::string& key, const SettingValue& value, const std::string& where) = 0;
  // Every key that was not given takes its default, or the value a given setting implies.
  virtual void ResolveImplied() = 0;
  // Throws std::invalid_argument "configuration: <key> must be ..." for the first bad value.
  virtual void Validate() const = 0;
  // The table's default of a key (before implications).
  virtual SettingValue Default(const std::string& key) const = 0;

  const SettingDesc* Find(const std::string& key) const;
  bool given(const std::string& key) const { return given_.count(key) > 0; }
  void MarkAllGiven();
  // "a, b, c": the keys, for messages.
  std::string KeyList() const;
  // `key = value` lines, in table order.
  std::string ToTomlLines() const;

 protected:
  std::set<std::string> given_;
};

// The TOML type of a field type.
template <typename T>
constexpr SettingType TypeOf() {
  if constexpr (std::is_same_v<T, bool>) return SettingType::kBool;
  else if constexpr (std::is_integral_v<T>) return SettingType::kInt;
  else if constexpr (std::is_floating_point_v<T>) return SettingType::kFloat;
  else return SettingType::kString;
}
template <typename T>
auto Widen(const T& v) {
  if constexpr (std::is_same_v<T, bool>) return v;
  else if constexpr (std::is_integral_v<T>) return static_cast<int64_t>(v);
  else if constexpr (std::is_floating_point_v<T>) return static_cast<double>(v);
  else return std::string(v);
}

// A range check for Add: lo <= v <= hi.
template <typename T>
std::pair<std::function<bool(const T&)>, std::string> InRange(T lo, T hi) {
  return {[lo, hi](const T& v) { return v >= lo && v <= hi; },
          "in [" + FormatSetting(SettingValue(Widen(lo))) + ", " +
              FormatSetting(SettingValue(Widen(hi))) + "]"};
}
template <typename T>
std::pair<std::function<bool(const T&)>, std::string> AtLeast(T lo) {
  return {[lo](const T& v) { return v >= lo; }, ">= " + FormatSetting(SettingValue(Widen(lo)))};
}
template <typename T>
std::pair<std::function<bool(const T&)>, std::string> Positive() {
  return {[](const T& v) { return v > T{0}; }, "positive"};
}

template <typename C>
class SettingsTable {
 public:
  struct Entry {
    SettingDesc desc;
    std::function<SettingValue(const C&)> get;
    std::function<void(C&, const SettingValue&, const std::string& where)> set;
    std::function<std::string(const C&)> check;  // "" when valid, else what is wrong
  };
  struct Implication {
    std::string key;
    SettingValue when;
    std::vector<std::pair<std::string, SettingValue>> defaults;
  };

  // A scalar field (bool, an integer type, double, std::string).
  template <typename T>
  SettingsTable& Add(std::string key, T C::*field, std::string help,
                     std::pair<std::function<bool(const T&)>, std::string> valid = {},
                     std::vector<std::string> aliases = {}) {
    Entry e;
    e.desc = {key, TypeOf<T>(), std::move(help), std::move(aliases), {}};
    e.get = [field](const C& c) { return SettingValue(Widen(c.*field)); };
    e.set = [field, key](C& c, const SettingValue& v, const std::string& where) {
      c.*field = Narrow<T>(v, key, where);
    };
    if (valid.first) {
      e.check = [field, key, valid](const C& c) {
        return valid.first(c.*field) ? std::string()
                                     : key + " must be " + valid.second + ", got " +
                                           FormatSetting(SettingValue(Widen(c.*field)));
      };
    }
    entries_.push_back(std::move(e));
    return *this;
  }

  // A field of an enum type E written as one of `names`.
  template <typename E>
  SettingsTable& Choice(std::string key, E C::*field, std::vector<std::pair<std::string, E>> names,
                        std::string help, std::vector<std::string> aliases = {}) {
    Entry e;
    e.desc = {key, SettingType::kString, std::move(help), std::move(aliases), {}};
    for (const auto& [n, v] : names) e.desc.choices.push_back(n);
    e.get = [field, names](const C& c) {
      for (const auto& [n, v] : names) {
        if (v == c.*field) return SettingValue(n);
      }
      return SettingValue(std::string("?"));
    };
    e.set = [field, names](C& c, const SettingValue& v, const std::string&) {
      for (const auto& [n, value] : names) {
        if (std::get<std::string>(v) == n) c.*field = value;
      }
    };
    entries_.push_back(std::move(e));
    return *this;
  }

  // A check across fields: returns "" or what is wrong ("replay_capacity must be >= batch").
  SettingsTable& Check(std::function<std::string(const C&)> check) {
    checks_.push_back(std::move(check));
    return *this;
  }

  // When `key` is `when` (given or not), `defaults` replace the table's defaults of keys that
  // were not given.
  SettingsTable& Implies(std::string key, SettingValue when,
                         std::vector<std::pair<std::string, SettingValue>> defaults) {
    implications_.push_back({std::move(key), std::move(when), std::move(defaults)});
    return *this;
  }

  const std::vector<Entry>& entries() const { return entries_; }
  const std::vector<Implication>& implications() const { return implications_; }
  const std::vector<std::function<std::string(const C&)>>& checks() const { return checks_; }

  // Type-erased settings holding `initial` (whose fields are the defaults).
  std::unique_ptr<Settings> Make(C initial = C{}) const;

 private:
  template <typename T>
  static T Narrow(const SettingValue& v, const std::string& key, const std::string& where) {
    if constexpr (std::is_same_v<T, bool>) {
      return std::get<bool>(v);
    } else if constexpr (std::is_integral_v<T>) {
      const int64_t x = std::get<int64_t>(v);
      if (std::is_unsigned_v<T> && x < 0) {
        throw std::invalid_argument(where + "'" + key + "' must not be negative");
      }
      return static_cast<T>(x);
    } else if constexpr (std::is_floating_point_v<T>) {
      return static_cast<T>(std::get<double>(v));
    } else {
      return std::get<std::string>(v);
    }
  }

  std::vector<Entry> entries_;
  std::vector<Implication> implications_;
  std::vector<std::function<std::string(const C&)>> checks_;
};

// Converts `value` to `desc`'s type where TOML allows (an integer for a float), else throws
// std::invalid_argument starting with `where`; checks choices.
SettingValue Coerce(const SettingDesc& desc, const SettingValue& value, const std::string& where);

template <typename C>
class TypedSettings final : public Settings {
 public:
  TypedSettings(const SettingsTable<C>* table, C initial)
      : table_(table), defaults_(initial), value_(std::move(initial)) {
    for (const auto& e : table_->entries()) descs_.push_back(e.desc);
  }
  std::unique_ptr<Settings> Clone() const override {
    return std::make_unique<TypedSettings<C>>(*this);
  }
  const std::vector<SettingDesc>& descs() const override { return descs_; }
  SettingValue Get(const std::string& key) const override { return entry(key).get(value_); }
  SettingValue Default(const std::string& key) const override { return entry(key).get(defaults_); }
  void Set(const std::string& key, const SettingValue& v, const std::string& where) override {
    const auto* e = TryEntry(key);
    if (e == nullptr) {
      throw std::invalid_argument(where + "unknown key '" + key + "'; known keys: " + KeyList());
    }
    e->set(value_, Coerce(e->desc, v, where), where);
    given_.insert(key);
  }
  void ResolveImplied() override {
    for (const auto& e : table_->entries()) {
      if (!given(e.desc.key)) e.set(value_, e.get(defaults_), "");
    }
    for (const auto& imp : table_->implications()) {
      if (Get(imp.key) != imp.when) continue;
      for (const auto& [k, v] : imp.defaults) {
        if (!given(k)) entry(k).set(value_, Coerce(entry(k).desc, v, ""), "");
      }
    }
  }
  void Validate() const override {
    for (const auto& e : table_->entries()) {
      if (!e.check) continue;
      const std::string what = e.check(value_);
      if (!what.empty()) throw std::invalid_argument("configuration: " + what);
    }
    for (const auto& check : table_->checks()) {
      const std::string what = check(value_);
      if (!what.empty()) throw std::invalid_argument("configuration: " + what);
    }
  }
  const C& value() const { return value_; }
  C& mutable_value() { return value_; }

 private:
  const typename SettingsTable<C>::Entry* TryEntry(const std::string& key) const {
    for (const auto& e : table_->entries()) {
      if (e.desc.key == key) return &e;
    }
    return nullptr;
  }
  const typename SettingsTable<C>::Entry& entry(const std::string& key) const {
    const auto* e = TryEntry(key);
    if (e == nullptr) throw std::logic_error("settings: no key '" + key + "'");
    return *e;
  }

  const SettingsTable<C>* table_;
  std::vector<SettingDesc> descs_;
  C defaults_, value_;
};

template <typename C>
std::unique_ptr<Settings> SettingsTable<C>::Make(C initial) const {
  return std::make_unique<TypedSettings<C>>(this, std::move(initial));
}

// The typed config behind type-erased settings of table C; throws std::logic_error otherwise.
template <typename C>
const C& SettingsOf(const Settings& s) {
  const auto* t = dynamic_cast<const TypedSettings<C>*>(&s);
  if (t == nullptr) throw std::logic_error("settings: not of the expected algorithm");
  return t->value();
}
template <typename C>
C& MutableSettingsOf(Settings& s) {
  auto* t = dynamic_cast<TypedSettings<C>*>(&s);
  if (t == nullptr) throw std::logic_error("settings: not of the expected algorithm");
  return t->mutable_value();
}

}  // namespace bsac::algo

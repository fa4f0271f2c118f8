#include "algo/settings.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace bsac::algo {

std::string ToString(SettingType type) {
  switch (type) {
    case SettingType::kBool: return "bool";
    case SettingType::kInt: return "int";
    case SettingType::kFloat: return "float";
    case SettingType::kString: return "string";
  }
  return "?";
}

std::string FlagOf(const std::string& key) {
  std::string flag = "--" + key;
  for (char& ch : flag) {
    if (ch == '_') ch = '-';
  }
  return flag;
}

namespace {

// TOML basic string: quotes, backslashes and control characters escaped.
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (const unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += static_cast<char>(ch);
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (ch < 0x20 || ch == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      out += buf;
    } else {
      out += static_cast<char>(ch);
    }
  }
  return out + "\"";
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  // std::to_chars without a precision gives the shortest text that reads back exactly; fixed
  // notation for the magnitudes settings have (0.0003 rather than 3e-04).
  char buf[400];
  const double m = std::fabs(v);
  const auto format = (m == 0 || (m >= 1e-6 && m < 1e15)) ? std::chars_format::fixed
                                                           : std::chars_format::scientific;
  const auto r = std::to_chars(buf, buf + sizeof buf, v, format);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // TOML floats need one of them
  return s;
}

}  // namespace

std::string FormatSetting(const SettingValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<int64_t>(&value)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&value)) return FormatDouble(*d);
  return Quote(std::get<std::string>(value));
}

SettingValue ParseSetting(SettingType type, const std::string& text, const std::string& where) {
  const auto bad = [&](const char* what) {
    return std::invalid_argument(where + "'" + text + "' is not " + what);
  };
  switch (type) {
    case SettingType::kBool:
      if (text == "true" || text == "1" || text == "yes" || text == "on") return true;
      if (text == "false" || text == "0" || text == "no" || text == "off") return false;
      throw bad("true or false");
    case SettingType::kInt: {
      int64_t v = 0;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size()) {
        // Integers written as floats (1e6, 300000.0) are accepted when exact.
        double d = 0;
        const auto rd = std::from_chars(text.data(), text.data() + text.size(), d);
        if (rd.ec == std::errc() && rd.ptr == text.data() + text.size() && std::isfinite(d) &&
            d == std::floor(d) && std::fabs(d) < 9.0e18) {
          return static_cast<int64_t>(d);
        }
        throw bad("an integer");
      }
      return v;
    }
    case SettingType::kFloat: {
      double v = 0;
      const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size()) throw bad("a number");
      return v;
    }
    case SettingType::kString:
      return text;
  }
  throw bad("a value");
}

SettingValue Coerce(const SettingDesc& desc, const SettingValue& value, const std::string& where) {
  const std::string what = where + "'" + desc.key + "' must be ";
  switch (desc.type) {
    case SettingType::kBool:
      if (!std::holds_alternative<bool>(value)) throw std::invalid_argument(what + "true or false");
      return value;
    case SettingType::kInt:
      if (!std::holds_alternative<int64_t>(value)) throw std::invalid_argument(what + "an integer");
      return value;
    case SettingType::kFloat:
      if (const auto* i = std::get_if<int64_t>(&value)) return static_cast<double>(*i);
      if (!std::holds_alternative<double>(value)) throw std::invalid_argument(what + "a number");
      return value;
    case SettingType::kString: {
      const auto* s = std::get_if<std::string>(&value);
      if (s == nullptr) throw std::invalid_argument(what + "a string");
      if (!desc.choices.empty()) {
        bool ok = false;
        std::string list;
        for (const auto& c : desc.choices) {
          ok = ok || c == *s;
          list += (list.empty() ? "" : ", ") + c;
        }
        if (!ok) {
          throw std::invalid_argument(where + "'" + desc.key + "' is \"" + *s +
                                      "\"; known: " + list);
        }
      }
      return value;
    }
  }
  return value;
}

const SettingDesc* Settings::Find(const std::string& key) const {
  for (const auto& d : descs()) {
    if (d.key == key) return &d;
  }
  return nullptr;
}

void Settings::MarkAllGiven() {
  for (const auto& d : descs()) given_.insert(d.key);
}

std::string Settings::KeyList() const {
  std::string s;
  for (const auto& d : descs()) s += (s.empty() ? "" : ", ") + d.key;
  return s;
}

std::string Settings::ToTomlLines() const {
  std::string s;
  for (const auto& d : descs()) s += d.key + " = " + FormatSetting(Get(d.key)) + "\n";
  return s;
}

}  // namespace bsac::algo

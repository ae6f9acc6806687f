#pragma once
// One name table per enum: the names an option accepts are parsed, printed, listed in --help
// and quoted in error messages from the same table, so that a new value is one row
// (docs/architecture.md, "Options").

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo {

// "a", "a or b", "a, b or c": a list of choices for a message or a help line.
std::string or_list(const std::vector<std::string>& names);

template <class E>
class NameTable {
 public:
  // `what` names the kind of value in messages ("aggregation", "sub-pixel method").
  NameTable(std::string what, std::initializer_list<std::pair<E, const char*>> entries)
      : what_(std::move(what)) {
    for (const auto& [value, name] : entries) entries_.emplace_back(value, name);
  }

  // The value's name. Every value of the enum has a row; a missing one is a bug.
  const std::string& name(E value) const {
    for (const auto& entry : entries_)
      if (entry.first == value) return entry.second;
    throw_runtime_error("no name for a value of ", what_);
  }
  bool knows(const std::string& text) const {
    for (const auto& entry : entries_)
      if (entry.second == text) return true;
    return false;
  }
  // Error(Usage) naming the accepted names when `text` is none of them.
  E parse(const std::string& text) const {
    for (const auto& entry : entries_)
      if (entry.second == text) return entry.first;
    throw_usage_error("unknown ", what_, " '", text, "': expected ", choices());
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : entries_) out.push_back(entry.second);
    return out;
  }
  std::string choices() const { return or_list(names()); }
  const std::string& what() const { return what_; }

 private:
  std::string what_;
  std::vector<std::pair<E, std::string>> entries_;
};

}  // namespace diastereo

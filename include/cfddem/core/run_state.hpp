// The small state of a run that a checkpoint carries besides the gas fields and the particles: named
// numbers, arrays and texts, each module under its own prefix ("run.", "coupler.", "budget.", "output.").
// Every rank holds the same record. A module writes its part with put(), and on restart reads it back
// with get(), which names the checkpoint and the entry when it is missing.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "cfddem/core/error.hpp"

namespace cfddem {

struct RunState {
  std::string source;  // the checkpoint it was read from, and the option or key that named it (for messages)
  std::string key = "--restart";
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::string> texts;

  void put(const std::string& key, double v) { values[key] = {v}; }
  void put(const std::string& key, std::vector<double> v) { values[key] = std::move(v); }
  void put_text(const std::string& key, std::string v) { texts[key] = std::move(v); }
  bool has(const std::string& key) const { return values.count(key) > 0; }

  const std::vector<double>& array(const std::string& key) const {
    auto it = values.find(key);
    if (it == values.end())
      throw InputError(this->key + ": '" + source + "': the checkpoint has no entry /run/" + key +
                       " (written by another version of cfddem, or damaged)");
    return it->second;
  }
  const std::vector<double>& array(const std::string& key, size_t n) const {
    const auto& a = array(key);
    if (a.size() != n)
      throw InputError(this->key + ": '" + source + "': /run/" + key + " holds " + std::to_string(a.size()) +
                       " values, expected " + std::to_string(n));
    return a;
  }
  double get(const std::string& key) const { return array(key, 1)[0]; }
  const std::string& text(const std::string& key) const {
    auto it = texts.find(key);
    if (it == texts.end()) throw InputError(this->key + ": '" + source + "': the checkpoint has no text /run/" + key);
    return it->second;
  }
};

}  // namespace cfddem

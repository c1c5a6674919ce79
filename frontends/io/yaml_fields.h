// Checks the YAML readers (cameras.yaml, map_server YAML, world files) share.
// Every error is an InputError naming the file and the line yaml-cpp
// recorded for the offending node (YAML::Mark).
#ifndef SIGHTLINE_FRONTENDS_IO_YAML_FIELDS_H_
#define SIGHTLINE_FRONTENDS_IO_YAML_FIELDS_H_

#include <yaml-cpp/yaml.h>

#include <string>
#include <utility>

namespace sightline::io {

class YamlFile {
 public:
  explicit YamlFile(std::string path) : path_(std::move(path)) {}

  // Reads the file (gzip aware) and parses it; a syntax error is "invalid
  // YAML: ..." at the line yaml-cpp names. The result is the top-level node.
  YAML::Node Load();

  // 1-based line, 0 when yaml-cpp has no mark (a node it created).
  static int Line(const YAML::Mark& mark);
  static int Line(const YAML::Node& node) { return Line(node.Mark()); }

  const std::string& path() const { return path_; }
  // Put before every problem from here on, e.g. "camera 'cam01': ".
  void set_context(std::string context) { context_ = std::move(context); }

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& problem) const;
  // "missing key 'key'" at the line of 'map', or at no line (0) when 'map' is
  // the top-level mapping that Load() returned.
  [[noreturn]] void FailMissingKey(const YAML::Node& map, const std::string& key) const;

  // yaml-cpp keeps the first of two equal keys silently: "duplicate key 'k'"
  // at the second.
  void CheckDuplicateKeys(const YAML::Node& map) const;

  // The value of 'key' in 'map'; a missing or empty value is an error.
  YAML::Node Required(const YAML::Node& map, const std::string& key) const;
  // A single value (not a list or mapping).
  std::string Scalar(const YAML::Node& node, const std::string& key) const;
  // A finite number: "'key': 'abc' is not a number".
  double Number(const YAML::Node& node, const std::string& key) const;
  // An integer in [lo, hi].
  long long Integer(const YAML::Node& node, const std::string& key, long long lo,
                    long long hi) const;

  // The checks behind Number and Integer on a scalar's text, for messages
  // that name the value another way: "<label>: 'abc' is not a number".
  double FiniteNumber(const YAML::Node& node, const std::string& text,
                      const std::string& label) const;
  long long IntegerIn(const YAML::Node& node, const std::string& text, const std::string& label,
                      long long lo, long long hi) const;

 private:
  std::string path_;
  std::string context_;
  YAML::Node root_;  // what Load() returned
};

// Writes what 'out' emitted to 'path' atomically (TextWriter), with a final
// newline. Throws InputError when the emitter reports an error.
void WriteYamlFile(const YAML::Emitter& out, const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_YAML_FIELDS_H_

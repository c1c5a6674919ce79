#include "frontends/io/yaml_fields.h"

#include <cmath>
#include <set>

#include "estimation/geometry/error.h"
#include "frontends/io/text_io.h"

namespace sightline::io {

YAML::Node YamlFile::Load() {
  const std::string text = ReadTextFile(path_);
  try {
    root_ = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path_, Line(e.mark), "invalid YAML: " + e.msg);
  }
  return root_;
}

int YamlFile::Line(const YAML::Mark& mark) {
  return mark.line >= 0 ? mark.line + 1 : 0;  // yaml-cpp counts from 0, null_mark is -1
}

void YamlFile::Fail(const YAML::Node& at, const std::string& problem) const {
  throw InputError(path_, Line(at), context_ + problem);
}

void YamlFile::FailMissingKey(const YAML::Node& map, const std::string& key) const {
  const std::string problem = "missing key '" + key + "'";
  // A key missing from the whole file has no line to point at.
  if (map.IsDefined() && map.is(root_)) throw InputError(path_, 0, context_ + problem);
  Fail(map, problem);
}

void YamlFile::CheckDuplicateKeys(const YAML::Node& map) const {
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (kv.first.IsScalar() && !seen.insert(kv.first.Scalar()).second) {
      Fail(kv.first, "duplicate key '" + kv.first.Scalar() + "'");
    }
  }
}

YAML::Node YamlFile::Required(const YAML::Node& map, const std::string& key) const {
  const YAML::Node node = map[key];
  if (!node.IsDefined()) FailMissingKey(map, key);
  if (node.IsNull()) {
    // yaml-cpp marks an empty value at the next token; name the key's line.
    for (const auto& kv : map) {
      if (kv.first.IsScalar() && kv.first.Scalar() == key) {
        Fail(kv.first, "'" + key + "' has no value");
      }
    }
    Fail(node, "'" + key + "' has no value");
  }
  return node;
}

std::string YamlFile::Scalar(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) Fail(node, "'" + key + "' must be a single value");
  return node.Scalar();
}

double YamlFile::Number(const YAML::Node& node, const std::string& key) const {
  return FiniteNumber(node, Scalar(node, key), "'" + key + "'");
}

long long YamlFile::Integer(const YAML::Node& node, const std::string& key, long long lo,
                            long long hi) const {
  return IntegerIn(node, Scalar(node, key), "'" + key + "'", lo, hi);
}

double YamlFile::FiniteNumber(const YAML::Node& node, const std::string& text,
                              const std::string& label) const {
  double v = 0.0;
  if (!ParseDouble(text, &v)) Fail(node, label + ": '" + text + "' is not a number");
  if (!std::isfinite(v)) Fail(node, label + ": '" + text + "' is not a finite number");
  return v;
}

long long YamlFile::IntegerIn(const YAML::Node& node, const std::string& text,
                              const std::string& label, long long lo, long long hi) const {
  long long v = 0;
  if (!ParseInt(text, &v)) Fail(node, label + ": '" + text + "' is not an integer");
  if (v < lo || v > hi) {
    Fail(node, label + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
  }
  return v;
}

void WriteYamlFile(const YAML::Emitter& out, const std::string& path) {
  if (!out.good()) throw InputError(path, 0, "YAML emitter error: " + out.GetLastError());
  TextWriter writer(path);
  writer.Write(out.c_str());
  writer.WriteLine("");
  writer.Commit();
}

}  // namespace sightline::io

// ROS map_server maps. The YAML keys and the pixel classification follow the
// ROS map_server documentation (wiki.ros.org/map_server, "YAML format") and
// nav2_map_server's map_io (the maintained implementation of the same
// format); the PGM layout follows the Netpbm specification (netpbm.sourceforge.net
// /doc/pgm.html): "P5"/"P2", whitespace-separated width, height and maxval,
// '#' comments to the end of the line in the header, then one byte per pixel
// (P5, maxval < 256) or decimal numbers (P2), rows from the top.
#include "frontends/io/map_server.h"

#include <yaml-cpp/yaml.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "estimation/geometry/error.h"
#include "frontends/io/text_io.h"
#include "frontends/io/yaml_fields.h"

namespace sightline::io {

namespace {

// map_saver's trinary pixel values (ROS map_saver, nav2 map_io).
constexpr uint8_t kFreePixel = 254;
constexpr uint8_t kOccupiedPixel = 0;
constexpr uint8_t kUnknownPixel = 205;

// Rejects absurd headers before allocating (2^30 pixels = 1 GiB).
constexpr long long kMaxPixels = 1LL << 30;

// ------------------------------------------------------------------ PGM

// Whole file, gzip-transparent (gzread passes plain files through).
std::string ReadBinaryFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "is a directory");
  gzFile gz = gzopen(path.c_str(), "rb");
  if (gz == nullptr) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  std::string data;
  char buf[1 << 16];
  while (true) {
    const int n = gzread(gz, buf, sizeof(buf));
    if (n < 0) {
      int err = 0;
      const std::string msg = gzerror(gz, &err);
      gzclose(gz);
      throw InputError(path, 0, "read error (truncated or corrupt file?): " + msg);
    }
    if (n == 0) break;
    data.append(buf, static_cast<size_t>(n));
  }
  gzclose(gz);
  return data;
}

bool IsPgmSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Tokenises the PGM header (and the P2 raster), skipping '#' comments and
// counting lines so errors can name them.
class PgmScanner {
 public:
  PgmScanner(const std::string& path, const std::string& data) : path_(path), data_(data) {}

  // Next whitespace-separated token; empty at the end of the data.
  std::string_view Token() {
    while (pos_ < data_.size()) {
      const char c = data_[pos_];
      if (c == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
      } else if (IsPgmSpace(c)) {
        if (c == '\n') ++line_;
        ++pos_;
      } else {
        break;
      }
    }
    const size_t start = pos_;
    while (pos_ < data_.size() && !IsPgmSpace(data_[pos_]) && data_[pos_] != '#') ++pos_;
    return std::string_view(data_).substr(start, pos_ - start);
  }

  // A decimal header value in [lo, hi].
  long long HeaderInteger(const std::string& name, long long lo, long long hi) {
    const std::string_view t = Token();
    if (t.empty()) Fail("header ends before the " + name + " (truncated file?)");
    long long v = 0;
    if (!ParseInt(t, &v) || t.front() == '-' || t.front() == '+') {
      Fail(name + " '" + std::string(t.substr(0, 20)) + "' is not a non-negative integer");
    }
    if (v < lo || v > hi) {
      Fail(name + " " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
    }
    return v;
  }

  // After maxval the format allows exactly one whitespace character before
  // the binary raster; a comment there would be raster data.
  void SkipSingleWhitespace() {
    if (pos_ >= data_.size() || !IsPgmSpace(data_[pos_])) {
      Fail("expected one whitespace character after maxval");
    }
    if (data_[pos_] == '\n') ++line_;
    ++pos_;
  }

  size_t pos() const { return pos_; }
  int line() const { return line_; }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(path_, line_, problem);
  }

 private:
  const std::string& path_;
  const std::string& data_;
  size_t pos_ = 0;
  int line_ = 1;
};

// -------------------------------------------------------------- YAML

double Threshold(const YamlFile& f, const YAML::Node& root, const std::string& key) {
  const YAML::Node node = f.Required(root, key);
  const double v = f.Number(node, key);
  if (v < 0.0 || v > 1.0) f.Fail(node, "'" + key + "' " + FormatDouble(v) + " is outside [0, 1]");
  return v;
}

MapMetadata ParseMetadata(const YamlFile& f, const YAML::Node& root) {
  MapMetadata m;

  const YAML::Node image = f.Required(root, "image");
  m.image = f.Scalar(image, "image");
  if (m.image.empty()) f.Fail(image, "'image' is empty");

  const YAML::Node resolution = f.Required(root, "resolution");
  m.resolution_m = f.Number(resolution, "resolution");
  if (!(m.resolution_m > 0.0)) {
    f.Fail(resolution, "'resolution' " + FormatDouble(m.resolution_m) + " must be > 0 (m/pixel)");
  }

  const YAML::Node origin = f.Required(root, "origin");
  if (!origin.IsSequence() || origin.size() != 3) {
    f.Fail(origin, "'origin' must be a list [x, y, yaw]");
  }
  m.origin_x_m = f.Number(origin[0], "origin x");
  m.origin_y_m = f.Number(origin[1], "origin y");
  m.origin_yaw_rad = f.Number(origin[2], "origin yaw");
  if (m.origin_yaw_rad != 0.0) {
    // The ROS wiki notes "many parts of the system currently ignore yaw";
    // OccupancyMap has no rotation, so refuse rather than misplace the map.
    f.Fail(origin[2], "'origin' yaw " + FormatDouble(m.origin_yaw_rad) +
                          " is not supported (only axis-aligned maps, yaw 0)");
  }

  const YAML::Node negate = f.Required(root, "negate");
  const std::string negate_text = f.Scalar(negate, "negate");
  if (negate_text == "0" || negate_text == "false") {
    m.negate = false;
  } else if (negate_text == "1" || negate_text == "true") {
    m.negate = true;
  } else {
    f.Fail(negate, "'negate' must be 0 or 1, got '" + negate_text + "'");
  }

  m.occupied_thresh = Threshold(f, root, "occupied_thresh");
  m.free_thresh = Threshold(f, root, "free_thresh");
  if (!(m.free_thresh < m.occupied_thresh)) {
    f.Fail(root["free_thresh"], "'free_thresh' " + FormatDouble(m.free_thresh) +
                                    " must be below 'occupied_thresh' " +
                                    FormatDouble(m.occupied_thresh));
  }

  // 'mode' is optional; map_server defaults to trinary.
  const YAML::Node mode = root["mode"];
  if (mode.IsDefined()) {
    const std::string text = f.Scalar(mode, "mode");
    if (text == "trinary") {
      m.mode = MapMetadata::Mode::kTrinary;
    } else if (text == "scale") {
      m.mode = MapMetadata::Mode::kScale;
    } else if (text == "raw") {
      m.mode = MapMetadata::Mode::kRaw;
    } else {
      f.Fail(mode, "'mode' must be trinary, scale or raw, got '" + text + "'");
    }
  }
  return m;
}

// One pixel to an occupancy value, as nav2_map_server's map_io does.
int8_t CellValue(uint8_t v, const MapMetadata& m) {
  if (m.mode == MapMetadata::Mode::kRaw) {
    // The pixel is the value; OccupancyGrid has no meaning above 100. nav2
    // ignores 'negate' here and so do we.
    return v <= 100 ? static_cast<int8_t>(v) : OccupancyMap::kUnknown;
  }
  const double occ = m.negate ? v / 255.0 : (255.0 - v) / 255.0;
  if (occ > m.occupied_thresh) return 100;
  if (occ < m.free_thresh) return 0;
  if (m.mode == MapMetadata::Mode::kTrinary) return OccupancyMap::kUnknown;
  const double ratio = (occ - m.free_thresh) / (m.occupied_thresh - m.free_thresh);
  return static_cast<int8_t>(std::rint(100.0 * ratio));
}

}  // namespace

GrayImage ReadPgm(const std::string& path) {
  const std::string data = ReadBinaryFile(path);
  if (data.empty()) throw InputError(path, 0, "empty file (expected a PGM image)");
  PgmScanner scan(path, data);
  const std::string_view magic = scan.Token();
  if (magic != "P5" && magic != "P2") {
    scan.Fail("not a PGM image: magic '" + std::string(magic.substr(0, 8)) +
              "', expected P5 (binary) or P2 (ASCII)");
  }
  const bool binary = magic == "P5";
  GrayImage image;
  image.width = static_cast<int>(scan.HeaderInteger("width", 0, INT32_MAX));
  image.height = static_cast<int>(scan.HeaderInteger("height", 0, INT32_MAX));
  const long long maxval = scan.HeaderInteger("maxval", 1, 65535);
  if (maxval != 255) {
    // 16-bit and rescaled PGMs are valid Netpbm but map_saver never writes
    // them, and the trinary thresholds assume 0..255.
    scan.Fail("maxval " + std::to_string(maxval) + " is not supported (only 8-bit, maxval 255)");
  }
  if (image.width == 0 || image.height == 0) {
    scan.Fail("empty image (" + std::to_string(image.width) + " x " + std::to_string(image.height) +
              " pixels)");
  }
  const long long count = static_cast<long long>(image.width) * image.height;
  if (count > kMaxPixels) {
    scan.Fail(std::to_string(image.width) + " x " + std::to_string(image.height) +
              " pixels is too large");
  }
  image.pixels.resize(static_cast<size_t>(count));

  if (binary) {
    scan.SkipSingleWhitespace();
    const size_t available = data.size() - scan.pos();
    if (available < static_cast<size_t>(count)) {
      throw InputError(path, 0,
                       "truncated pixel data: " + std::to_string(image.width) + " x " +
                           std::to_string(image.height) + " needs " + std::to_string(count) +
                           " bytes, the file has " + std::to_string(available));
    }
    std::memcpy(image.pixels.data(), data.data() + scan.pos(), static_cast<size_t>(count));
    // Trailing whitespace (a final newline) is harmless; other bytes mean the
    // header's size is wrong.
    for (size_t i = scan.pos() + static_cast<size_t>(count); i < data.size(); ++i) {
      if (!IsPgmSpace(data[i])) {
        throw InputError(path, 0,
                         std::to_string(data.size() - scan.pos() - count) +
                             " bytes after the pixel data (wrong width or height?)");
      }
    }
    return image;
  }

  for (long long i = 0; i < count; ++i) {
    const std::string_view t = scan.Token();
    if (t.empty()) {
      throw InputError(path, 0,
                       "truncated pixel data: " + std::to_string(i) + " of " +
                           std::to_string(count) + " values");
    }
    long long v = 0;
    if (!ParseInt(t, &v) || v < 0 || v > maxval) {
      scan.Fail("pixel " + std::to_string(i) + ": '" + std::string(t.substr(0, 20)) +
                "' is not an integer in [0, " + std::to_string(maxval) + "]");
    }
    image.pixels[static_cast<size_t>(i)] = static_cast<uint8_t>(v);
  }
  if (!scan.Token().empty()) scan.Fail("more pixel values than width x height");
  return image;
}

void WritePgm(const GrayImage& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height) {
    throw InputError(path, 0,
                     "cannot write a " + std::to_string(image.width) + " x " +
                         std::to_string(image.height) + " image with " +
                         std::to_string(image.pixels.size()) + " pixels");
  }
  TextWriter writer(path);
  writer.Write("P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) +
               "\n255\n");
  writer.Write(
      std::string_view(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size()));
  writer.Commit();
}

LoadedMap ReadMapServer(const std::string& yaml_path) {
  YamlFile f(yaml_path);
  const YAML::Node root = f.Load();
  if (root.IsNull()) throw InputError(yaml_path, 0, "empty file (expected map_server YAML)");
  if (!root.IsMap()) f.Fail(root, "expected a mapping of map_server keys");
  // A repeated key is almost always an editing mistake, so name it.
  f.CheckDuplicateKeys(root);

  LoadedMap out;
  out.metadata = ParseMetadata(f, root);
  out.image_path = ResolveRelativeTo(yaml_path, out.metadata.image);
  std::error_code ec;
  if (!std::filesystem::exists(out.image_path, ec)) {
    // Name the YAML line that points at the missing file, not just the path.
    f.Fail(root["image"],
           "image '" + out.metadata.image + "' not found (looked for " + out.image_path + ")");
  }
  const GrayImage image = ReadPgm(out.image_path);

  GridGeometry g;
  g.resolution_m = out.metadata.resolution_m;
  g.origin_m = Eigen::Vector2d(out.metadata.origin_x_m, out.metadata.origin_y_m);
  g.width = image.width;
  g.height = image.height;
  out.map = OccupancyMap(g, OccupancyMap::kUnknown);
  // Image row 0 is the top (max y); map row 0 is the bottom.
  for (int r = 0; r < image.height; ++r) {
    const uint8_t* row = image.pixels.data() + static_cast<size_t>(r) * image.width;
    for (int c = 0; c < image.width; ++c) {
      out.map.set({c, image.height - 1 - r}, CellValue(row[c], out.metadata));
    }
  }
  return out;
}

void WriteMapServer(const OccupancyMap& map, const std::string& yaml_path, double occupied_thresh,
                    double free_thresh) {
  if (map.empty()) throw InputError(yaml_path, 0, "cannot write an empty map");
  const GridGeometry& g = map.geometry();
  if (!(g.resolution_m > 0.0) || !std::isfinite(g.resolution_m) || !g.origin_m.allFinite()) {
    throw InputError(yaml_path, 0, "cannot write a map with a bad resolution or origin");
  }
  if (!(free_thresh >= 0.0 && free_thresh < occupied_thresh && occupied_thresh <= 1.0)) {
    throw InputError(yaml_path, 0,
                     "thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1, got " +
                         FormatDouble(free_thresh) + " and " + FormatDouble(occupied_thresh));
  }
  // The file must read back to the same three classes: 254, 205 and 0 are
  // p = 1/255, 50/255 and 1. With free_thresh above 50/255 (= 0.19608, e.g.
  // nav2's default 0.25) map_server reads every unknown pixel as free
  // (slam_toolbox issue #587), so refuse such thresholds.
  const double p_free = (255.0 - kFreePixel) / 255.0;
  const double p_unknown = (255.0 - kUnknownPixel) / 255.0;
  const double p_occupied = (255.0 - kOccupiedPixel) / 255.0;
  if (!(p_free < free_thresh && free_thresh <= p_unknown && p_unknown <= occupied_thresh &&
        occupied_thresh < p_occupied)) {
    throw InputError(yaml_path, 0,
                     "thresholds free " + FormatDouble(free_thresh) + ", occupied " +
                         FormatDouble(occupied_thresh) +
                         " would not read the written pixels back as free (254), unknown "
                         "(205) and occupied (0): need 1/255 < free_thresh <= 50/255 <= "
                         "occupied_thresh < 1");
  }

  GrayImage image;
  image.width = map.width();
  image.height = map.height();
  image.pixels.resize(static_cast<size_t>(image.width) * image.height);
  for (int y = 0; y < map.height(); ++y) {
    const int r = map.height() - 1 - y;
    for (int x = 0; x < map.width(); ++x) {
      const int8_t v = map.at({x, y});
      uint8_t pixel = kUnknownPixel;
      if (v >= 0) {
        const double p = v / 100.0;
        if (p > occupied_thresh) {
          pixel = kOccupiedPixel;
        } else if (p < free_thresh) {
          pixel = kFreePixel;
        }
      }
      image.pixels[static_cast<size_t>(r) * image.width + x] = pixel;
    }
  }

  std::filesystem::path image_path(yaml_path);
  if (image_path.extension() == ".gz") image_path.replace_extension();
  image_path.replace_extension(".pgm");
  WritePgm(image, image_path.string());

  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "image" << YAML::Value << image_path.filename().string();
  out << YAML::Key << "mode" << YAML::Value << "trinary";
  out << YAML::Key << "resolution" << YAML::Value << FormatDouble(g.resolution_m);
  out << YAML::Key << "origin" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << FormatDouble(g.origin_m.x()) << FormatDouble(g.origin_m.y()) << "0" << YAML::EndSeq;
  out << YAML::Key << "negate" << YAML::Value << "0";
  out << YAML::Key << "occupied_thresh" << YAML::Value << FormatDouble(occupied_thresh);
  out << YAML::Key << "free_thresh" << YAML::Value << FormatDouble(free_thresh);
  out << YAML::EndMap;
  WriteYamlFile(out, yaml_path);
}

}  // namespace sightline::io

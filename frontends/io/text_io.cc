#include "frontends/io/text_io.h"

#include <zlib.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

namespace sightline::io {

namespace {
std::string Quote(std::string_view s) {
  constexpr size_t kMax = 40;
  std::string out = "'";
  out += s.size() > kMax ? std::string(s.substr(0, kMax)) + "..." : std::string(s);
  return out + "'";
}
}  // namespace

// ---------------------------------------------------------------- LineReader

LineReader::LineReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "is a directory");
  gz_ = gzopen(path.c_str(), "rb");
  if (gz_ == nullptr)
    throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  gzbuffer(static_cast<gzFile>(gz_), 1 << 17);
}

LineReader::~LineReader() {
  if (gz_ != nullptr) gzclose(static_cast<gzFile>(gz_));
}

bool LineReader::Next(std::string* line) {
  line->clear();
  gzFile gz = static_cast<gzFile>(gz_);
  // Refill buffer_ until it holds a whole line (or the file ends).
  size_t newline = buffer_.find('\n', buffer_pos_);
  while (newline == std::string::npos && !eof_) {
    if (buffer_pos_ > 0) {
      buffer_.erase(0, buffer_pos_);
      buffer_pos_ = 0;
    }
    char chunk[1 << 16];
    const int n = gzread(gz, chunk, sizeof(chunk));
    if (n < 0) {
      int err = 0;
      const char* msg = gzerror(gz, &err);
      ++line_number_;
      Fail(std::string("read error (truncated or corrupt file?): ") + msg);
    }
    if (n == 0) {
      eof_ = true;
      // zlib reports a gzip stream cut short only through gzerror.
      int err = 0;
      const char* msg = gzerror(gz, &err);
      if (err != Z_OK && err != Z_STREAM_END) {
        ++line_number_;
        Fail(std::string("read error (truncated or corrupt file?): ") + msg);
      }
      break;
    }
    const size_t old_size = buffer_.size();
    buffer_.append(chunk, static_cast<size_t>(n));
    newline = buffer_.find('\n', old_size);
  }
  if (buffer_pos_ >= buffer_.size()) return false;
  const size_t end = newline == std::string::npos ? buffer_.size() : newline;
  line->assign(buffer_, buffer_pos_, end - buffer_pos_);
  unterminated_ = newline == std::string::npos;
  buffer_pos_ = newline == std::string::npos ? buffer_.size() : newline + 1;
  ++line_number_;
  if (line->find('\0') != std::string::npos) Fail("contains a NUL byte (binary file?)");
  while (!line->empty() && line->back() == '\r') line->pop_back();
  return true;
}

void LineReader::Fail(const std::string& problem) const {
  throw InputError(path_, line_number_, problem);
}

InputError LineReader::WithTruncationNote(const InputError& e) const {
  if (!unterminated_) return e;
  return InputError(
      e.file(), e.line(),
      e.problem() + " (the file ends in this line without a newline: truncated file?)");
}

std::string ReadTextFile(const std::string& path) {
  LineReader reader(path);
  std::string all, line;
  while (reader.Next(&line)) {
    all += line;
    all += '\n';
  }
  return all;
}

// ------------------------------------------------------------------ fields

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool IsBlankOrComment(std::string_view line) {
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == '\r') continue;
    return c == '#';
  }
  return true;
}

bool ParseDouble(std::string_view token, double* out) {
  if (!token.empty() && token.front() == '+') {
    token.remove_prefix(1);
    if (!token.empty() && (token.front() == '-' || token.front() == '+')) return false;  // "+-5"
  }
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports overflow and underflow alike; decide which.
    *out = std::strtod(std::string(token).c_str(), nullptr);
    return ptr == end;
  }
  return ec == std::errc() && ptr == end;
}

bool ParseInt(std::string_view token, long long* out) {
  if (!token.empty() && token.front() == '+') {
    token.remove_prefix(1);
    if (!token.empty() && (token.front() == '-' || token.front() == '+')) return false;
  }
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  return ec == std::errc() && ptr == end;
}

FieldCursor::FieldCursor(const std::vector<std::string_view>& fields, std::string file, int line,
                         std::string record, size_t first)
    : fields_(fields),
      file_(std::move(file)),
      line_(line),
      record_(std::move(record)),
      pos_(first) {}

void FieldCursor::Fail(const std::string& problem) const { FailAs(record_, problem); }

void FieldCursor::FailAs(const std::string& record, const std::string& problem) const {
  throw InputError(file_, line_, record + ": " + problem);
}

std::string_view FieldCursor::Take(const std::string& name) {
  if (pos_ >= fields_.size()) {
    Fail("line ends after " + std::to_string(fields_.size()) + " fields, expected field " +
         std::to_string(pos_ + 1) + " (" + name + ") (truncated line?)");
  }
  return fields_[pos_++];
}

double FieldCursor::AnyDouble(const std::string& name) {
  const std::string_view t = Take(name);
  double v;
  if (!ParseDouble(t, &v)) {
    Fail("field " + std::to_string(pos_) + " (" + name + "): " + Quote(t) + " is not a number");
  }
  return v;
}

double FieldCursor::Finite(const std::string& name) {
  const double v = AnyDouble(name);
  if (!std::isfinite(v)) {
    Fail("field " + std::to_string(pos_) + " (" + name + "): " + Quote(fields_[pos_ - 1]) +
         " is not a finite number");
  }
  return v;
}

double FieldCursor::Positive(const std::string& name) {
  const double v = Finite(name);
  if (!(v > 0.0)) {
    Fail("field " + std::to_string(pos_) + " (" + name + "): " + Quote(fields_[pos_ - 1]) +
         " must be > 0");
  }
  return v;
}

long long FieldCursor::Integer(const std::string& name) {
  const std::string_view t = Take(name);
  long long v;
  if (!ParseInt(t, &v)) {
    Fail("field " + std::to_string(pos_) + " (" + name + "): " + Quote(t) + " is not an integer");
  }
  return v;
}

long long FieldCursor::IntegerIn(const std::string& name, long long lo, long long hi) {
  const long long v = Integer(name);
  if (v < lo || v > hi) {
    Fail("field " + std::to_string(pos_) + " (" + name + "): " + std::to_string(v) +
         " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

std::string FieldCursor::Word(const std::string& name) { return std::string(Take(name)); }

void FieldCursor::ExpectEnd() const {
  if (pos_ != fields_.size()) {
    Fail("expected " + std::to_string(pos_) + " fields, found " + std::to_string(fields_.size()) +
         " (extra field " + Quote(fields_[pos_]) + ")");
  }
}

TranslationQuaternion ReadTranslationQuaternion(FieldCursor& c, double norm_tolerance,
                                                const std::string& what) {
  TranslationQuaternion p;
  p.translation.x() = c.Finite("x");
  p.translation.y() = c.Finite("y");
  p.translation.z() = c.Finite("z");
  const double qx = c.Finite("qx");
  const double qy = c.Finite("qy");
  const double qz = c.Finite("qz");
  const double qw = c.Finite("qw");
  p.rotation = Eigen::Quaterniond(qw, qx, qy, qz);
  const double norm = p.rotation.norm();
  if (!(std::abs(norm - 1.0) <= norm_tolerance)) {
    if (what.empty()) {
      c.Fail("quaternion (qx qy qz qw) = (" + FormatDouble(qx) + " " + FormatDouble(qy) + " " +
             FormatDouble(qz) + " " + FormatDouble(qw) + ") has norm " + FormatDouble(norm) +
             ", not 1");
    }
    c.FailAs(what, "quaternion (qx qy qz qw) has norm " + FormatShort(norm) +
                       ", expected 1 (tolerance " + FormatDouble(norm_tolerance) + ")");
  }
  return p;
}

// ------------------------------------------------------------------ output

std::array<double, 7> TranslationQuaternionFields(const Pose3& pose) {
  Eigen::Quaterniond q(pose.linear());
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d t = pose.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

std::string FormatDouble(double v) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("nan");
}

std::string FormatShort(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

std::string FormatFixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

TextWriter::TextWriter(const std::string& path) : path_(path), tmp_path_(path + ".tmp") {
  const bool gz = path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  if (gz) {
    gz_ = gzopen(tmp_path_.c_str(), "wb6");
    if (gz_ == nullptr) {
      throw InputError(path, 0, std::string("cannot write: ") + std::strerror(errno));
    }
  } else {
    file_ = std::fopen(tmp_path_.c_str(), "wb");
    if (file_ == nullptr) {
      throw InputError(path, 0, std::string("cannot write: ") + std::strerror(errno));
    }
  }
}

TextWriter::~TextWriter() {
  if (committed_) return;
  if (file_ != nullptr) std::fclose(file_);
  if (gz_ != nullptr) gzclose(static_cast<gzFile>(gz_));
  std::remove(tmp_path_.c_str());
}

void TextWriter::Write(std::string_view text) {
  if (text.empty()) return;
  bool ok;
  if (gz_ != nullptr) {
    ok = gzwrite(static_cast<gzFile>(gz_), text.data(), static_cast<unsigned>(text.size())) ==
         static_cast<int>(text.size());
  } else {
    ok = std::fwrite(text.data(), 1, text.size(), file_) == text.size();
  }
  if (!ok) throw InputError(path_, 0, "write failed (disk full?)");
}

void TextWriter::Commit() {
  if (committed_) return;
  bool ok = true;
  if (gz_ != nullptr) {
    ok = gzclose(static_cast<gzFile>(gz_)) == Z_OK;
    gz_ = nullptr;
  } else {
    ok = std::fclose(file_) == 0;
    file_ = nullptr;
  }
  if (!ok) throw InputError(path_, 0, "write failed while closing (disk full?)");
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    throw InputError(path_, 0,
                     std::string("cannot rename temporary file: ") + std::strerror(errno));
  }
  committed_ = true;
}

void EnsureDirectory(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, 0, "cannot create directory: " + ec.message());
}

std::string ResolveRelativeTo(const std::string& file, const std::string& relative) {
  const std::filesystem::path rel(relative);
  if (rel.is_absolute()) return relative;
  return (std::filesystem::path(file).parent_path() / rel).lexically_normal().string();
}

}  // namespace sightline::io

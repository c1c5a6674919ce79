// Line-oriented text input and output shared by every file format reader and
// writer: transparent gzip, 1-based line numbers, and field parsing whose
// errors name the file, the line, the record and the field (STYLE.md,
// practice 5).
#ifndef SIGHTLINE_FRONTENDS_IO_TEXT_IO_H_
#define SIGHTLINE_FRONTENDS_IO_TEXT_IO_H_

#include <Eigen/Geometry>
#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "estimation/geometry/error.h"
#include "estimation/geometry/pose3.h"

namespace sightline::io {

// Reads a plain or gzip-compressed text file line by line.
class LineReader {
 public:
  // Throws InputError when the file cannot be opened.
  explicit LineReader(const std::string& path);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // Reads the next line without its end-of-line characters. Returns false at
  // the end of the file; throws InputError on a read error or a NUL byte.
  bool Next(std::string* line);
  int line_number() const { return line_number_; }
  const std::string& path() const { return path_; }
  // True when the last line read had no final newline (a truncated file).
  bool last_line_unterminated() const { return unterminated_; }

  [[noreturn]] void Fail(const std::string& problem) const;
  // 'e', raised for the last line read, with a note when that line has no
  // final newline (a truncated file is then the likely cause).
  InputError WithTruncationNote(const InputError& e) const;

 private:
  std::string path_;
  void* gz_ = nullptr;     // gzFile
  std::string buffer_;     // decompressed bytes not yet returned
  size_t buffer_pos_ = 0;  // start of the next line in buffer_
  bool eof_ = false;
  int line_number_ = 0;
  bool unterminated_ = false;
};

// Whole file (gzip aware). Throws InputError when it cannot be read.
std::string ReadTextFile(const std::string& path);

// Splits on spaces and tabs; no empty tokens.
std::vector<std::string_view> SplitFields(std::string_view line);
// True for lines that are empty, blank or start with '#' (after blanks).
bool IsBlankOrComment(std::string_view line);

// Strict number parsing: the whole token must be the number.
bool ParseDouble(std::string_view token, double* out);  // accepts nan/inf: check yourself
bool ParseInt(std::string_view token, long long* out);

// Walks the fields of one record, e.g. FieldCursor c(tokens, reader, "FLASER");
// c.Finite("range") ... c.ExpectEnd(); every failure throws an InputError such as
// "log.clf:12: FLASER: field 5 (range 4): 'abc' is not a number".
class FieldCursor {
 public:
  FieldCursor(const std::vector<std::string_view>& fields, std::string file, int line,
              std::string record, size_t first = 1);

  size_t remaining() const { return fields_.size() - pos_; }
  size_t position() const { return pos_; }
  // A finite double.
  double Finite(const std::string& name);
  // A finite double > 0.
  double Positive(const std::string& name);
  // A double that may be nan or inf (only where a format defines that).
  double AnyDouble(const std::string& name);
  long long Integer(const std::string& name);
  // An integer in [lo, hi].
  long long IntegerIn(const std::string& name, long long lo, long long hi);
  std::string Word(const std::string& name);
  // Throws unless all fields were consumed.
  void ExpectEnd() const;
  [[noreturn]] void Fail(const std::string& problem) const;
  // Fail naming 'record' (e.g. "EDGE_SE3:QUAT 0->1") instead of the cursor's.
  [[noreturn]] void FailAs(const std::string& record, const std::string& problem) const;

 private:
  std::string_view Take(const std::string& name);

  const std::vector<std::string_view>& fields_;
  std::string file_;
  int line_;
  std::string record_;
  size_t pos_;
};

// A 3D pose as text files write it, "x y z qx qy qz qw": the translation and
// a rotation quaternion in Eigen's/ROS's (x, y, z, w) order.
struct TranslationQuaternion {
  Eigen::Vector3d translation;
  Eigen::Quaterniond rotation;  // as read: unit norm within the tolerance
};

// Reads the seven fields "x y z qx qy qz qw". Text files round quaternions,
// so the norm must be 1 within 'norm_tolerance'. Otherwise, with 'what'
// empty, the cursor fails with "quaternion (qx qy qz qw) = (...) has norm N,
// not 1"; with 'what' given, with "<what>: quaternion (qx qy qz qw) has norm
// N, expected 1 (tolerance T)".
TranslationQuaternion ReadTranslationQuaternion(FieldCursor& c, double norm_tolerance,
                                                const std::string& what = "");
// The seven numbers "x y z qx qy qz qw" of 'pose', with qw >= 0 (q and -q
// are the same rotation; a non-negative w is the usual choice).
std::array<double, 7> TranslationQuaternionFields(const Pose3& pose);

// Shortest text that reads back to exactly the same double.
std::string FormatDouble(double v);
// Diagnostic numbers: 6 significant digits read better than a 17-digit
// expansion.
std::string FormatShort(double v);
// Fixed decimals, for human-sized fields (CARMEN ranges).
std::string FormatFixed(double v, int decimals);

// Writes a text file atomically: to 'path.tmp' first, renamed over 'path' by
// Commit(). Gzip-compressed when 'path' ends in ".gz". A writer destroyed
// without Commit() removes its temporary file, so a failed write never leaves
// a half-written result in place of a good one. Throws InputError on I/O
// errors.
class TextWriter {
 public:
  explicit TextWriter(const std::string& path);
  ~TextWriter();
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;

  void Write(std::string_view text);
  void WriteLine(std::string_view line) {
    Write(line);
    Write("\n");
  }
  void Commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string tmp_path_;
  FILE* file_ = nullptr;
  void* gz_ = nullptr;
  bool committed_ = false;
};

// Creates 'dir' and its parents; throws InputError on failure.
void EnsureDirectory(const std::string& dir);
// 'relative' resolved against the directory of 'file' (absolute paths unchanged).
std::string ResolveRelativeTo(const std::string& file, const std::string& relative);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_TEXT_IO_H_

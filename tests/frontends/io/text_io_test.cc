#include "frontends/io/text_io.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using sightline::testing::ScratchDir;
using sightline::testing::ThrowsInputError;
using sightline::testing::WriteScratchFile;

std::vector<std::string> ReadAllLines(const std::string& path) {
  LineReader reader(path);
  std::vector<std::string> lines;
  std::string line;
  while (reader.Next(&line)) lines.push_back(line);
  return lines;
}

// Writes 'content' gzip-compressed with zlib directly, independent of TextWriter.
std::string WriteGzipFile(const std::string& name, const std::string& content) {
  const std::string path = ScratchDir() + "/" + name;
  gzFile gz = gzopen(path.c_str(), "wb9");
  EXPECT_NE(gz, nullptr);
  EXPECT_EQ(gzwrite(gz, content.data(), static_cast<unsigned>(content.size())),
            static_cast<int>(content.size()));
  EXPECT_EQ(gzclose(gz), Z_OK);
  return path;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---------------------------------------------------------------- LineReader

TEST(LineReaderTest, ReadsPlainFileWithLineNumbers) {
  const std::string path = WriteScratchFile("plain.txt", "first\n\n  third line \r\nlast\n");
  LineReader reader(path);
  std::string line;
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_EQ(line, "first");
  EXPECT_EQ(reader.line_number(), 1);
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_EQ(line, "");
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_EQ(line, "  third line ");  // CR LF ending removed, blanks kept
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_EQ(line, "last");
  EXPECT_EQ(reader.line_number(), 4);
  EXPECT_FALSE(reader.last_line_unterminated());
  EXPECT_FALSE(reader.Next(&line));
  EXPECT_EQ(reader.path(), path);
}

TEST(LineReaderTest, ReadsGzipFileTransparently) {
  std::string content;
  for (int i = 0; i < 5000; ++i) content += "line " + std::to_string(i) + "\n";
  const std::string path = WriteGzipFile("lines.txt.gz", content);
  const std::vector<std::string> lines = ReadAllLines(path);
  ASSERT_EQ(lines.size(), 5000u);
  EXPECT_EQ(lines.front(), "line 0");
  EXPECT_EQ(lines.back(), "line 4999");
}

TEST(LineReaderTest, ReadsLinesLongerThanItsBuffer) {
  const std::string long_line(20000, 'x');
  const std::string path = WriteScratchFile("long.txt", long_line + "\nshort\n");
  const std::vector<std::string> lines = ReadAllLines(path);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], long_line);
  EXPECT_EQ(lines[1], "short");
}

TEST(LineReaderTest, FlagsUnterminatedLastLine) {
  const std::string path = WriteScratchFile("cut.txt", "complete\ncut off");
  LineReader reader(path);
  std::string line;
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_FALSE(reader.last_line_unterminated());
  ASSERT_TRUE(reader.Next(&line));
  EXPECT_EQ(line, "cut off");
  EXPECT_TRUE(reader.last_line_unterminated());
  EXPECT_FALSE(reader.Next(&line));
}

TEST(LineReaderTest, RejectsNulByteNamingTheLine) {
  const std::string path = WriteScratchFile("nul.txt", std::string("good\nba\0d\nmore\n", 15));
  EXPECT_TRUE(ThrowsInputError([&] { ReadAllLines(path); }, {path, ":2:", "NUL byte"}));
}

TEST(LineReaderTest, RejectsNulByteInUnterminatedLastLine) {
  const std::string path = WriteScratchFile("nul_end.txt", std::string("good\nba\0d", 9));
  EXPECT_TRUE(ThrowsInputError([&] { ReadAllLines(path); }, {path, ":2:", "NUL byte"}));
}

TEST(LineReaderTest, MissingFileAndDirectoryThrow) {
  const std::string dir = ScratchDir();
  EXPECT_TRUE(ThrowsInputError([&] { LineReader r(dir + "/missing.txt"); },
                               {"missing.txt", "cannot open"}));
  EXPECT_TRUE(ThrowsInputError([&] { LineReader r(dir); }, {dir, "is a directory"}));
}

TEST(LineReaderTest, TruncatedGzipIsAnInputError) {
  std::string content;
  for (int i = 0; i < 20000; ++i) content += std::to_string(i * 7919 % 100003) + " abc\n";
  const std::string full = Slurp(WriteGzipFile("full.gz", content));
  ASSERT_GT(full.size(), 1000u);
  const std::string path = WriteScratchFile("half.gz", full.substr(0, full.size() / 2));
  EXPECT_TRUE(ThrowsInputError([&] { ReadAllLines(path); }, {path, "truncated or corrupt"}));
}

TEST(ReadTextFileTest, ReturnsWholeFileWithNewlines) {
  const std::string path = WriteScratchFile("a.txt", "a\r\nb");
  EXPECT_EQ(ReadTextFile(path), "a\nb\n");
}

// ------------------------------------------------------------------ fields

TEST(SplitFieldsTest, SplitsOnSpacesAndTabs) {
  const std::vector<std::string_view> f = SplitFields("  a\tbb   c \t");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], "a");
  EXPECT_EQ(f[1], "bb");
  EXPECT_EQ(f[2], "c");
  EXPECT_TRUE(SplitFields(" \t ").empty());
}

TEST(IsBlankOrCommentTest, Classifies) {
  EXPECT_TRUE(IsBlankOrComment(""));
  EXPECT_TRUE(IsBlankOrComment("  \t\r"));
  EXPECT_TRUE(IsBlankOrComment("# comment"));
  EXPECT_TRUE(IsBlankOrComment("   # indented comment"));
  EXPECT_FALSE(IsBlankOrComment("ODOM 1 2 # trailing"));
}

TEST(ParseDoubleTest, AcceptsWholeNumbersOnly) {
  double v = 0.0;
  EXPECT_TRUE(ParseDouble("1.5", &v));
  EXPECT_EQ(v, 1.5);
  EXPECT_TRUE(ParseDouble("-2e-3", &v));
  EXPECT_EQ(v, -2e-3);
  EXPECT_TRUE(ParseDouble("+4", &v));
  EXPECT_EQ(v, 4.0);
  EXPECT_TRUE(ParseDouble("81.91", &v));
  EXPECT_EQ(v, 81.91);

  EXPECT_FALSE(ParseDouble("1.5x", &v));
  EXPECT_FALSE(ParseDouble("", &v));
  EXPECT_FALSE(ParseDouble("+", &v));
  EXPECT_FALSE(ParseDouble("++1", &v));
  EXPECT_FALSE(ParseDouble(" 1", &v));
  EXPECT_FALSE(ParseDouble("1 ", &v));
  EXPECT_FALSE(ParseDouble("1,5", &v));
  EXPECT_FALSE(ParseDouble("abc", &v));
  EXPECT_FALSE(ParseDouble("0x10", &v));
  EXPECT_FALSE(ParseDouble("+-5", &v));
  EXPECT_FALSE(ParseDouble("++5", &v));
  long long n = 0;
  EXPECT_FALSE(ParseInt("+-5", &n));
  EXPECT_TRUE(ParseInt("+5", &n));
  EXPECT_EQ(n, 5);
}

TEST(ParseDoubleTest, AcceptsNanAndInfForTheCallerToCheck) {
  double v = 0.0;
  EXPECT_TRUE(ParseDouble("nan", &v));
  EXPECT_TRUE(std::isnan(v));
  EXPECT_TRUE(ParseDouble("-inf", &v));
  EXPECT_TRUE(std::isinf(v) && v < 0.0);
  // Overflow reads as infinity, so Finite() rejects it as non-finite.
  EXPECT_TRUE(ParseDouble("1e400", &v));
  EXPECT_TRUE(std::isinf(v));
  EXPECT_TRUE(ParseDouble("1e-400", &v));
  EXPECT_EQ(v, 0.0);
}

TEST(ParseIntTest, AcceptsWholeIntegersOnly) {
  long long v = 0;
  EXPECT_TRUE(ParseInt("361", &v));
  EXPECT_EQ(v, 361);
  EXPECT_TRUE(ParseInt("-7", &v));
  EXPECT_EQ(v, -7);
  EXPECT_FALSE(ParseInt("361.0", &v));
  EXPECT_FALSE(ParseInt("1e3", &v));
  EXPECT_FALSE(ParseInt("", &v));
  EXPECT_FALSE(ParseInt("12a", &v));
  EXPECT_FALSE(ParseInt("99999999999999999999", &v));
}

class FieldCursorTest : public ::testing::Test {
 protected:
  // Parses 'line' as the record on line 12 of "log.clf".
  FieldCursor Cursor(const std::string& line) {
    line_ = line;
    fields_ = SplitFields(line_);
    return FieldCursor(fields_, "log.clf", 12, "FLASER");
  }
  std::string line_;
  std::vector<std::string_view> fields_;
};

TEST_F(FieldCursorTest, ReadsFieldsInOrder) {
  FieldCursor c = Cursor("FLASER 3 1.5 -2 nan word");
  EXPECT_EQ(c.remaining(), 5u);
  EXPECT_EQ(c.IntegerIn("count", 1, 10), 3);
  EXPECT_EQ(c.Positive("a"), 1.5);
  EXPECT_EQ(c.Finite("b"), -2.0);
  EXPECT_TRUE(std::isnan(c.AnyDouble("c")));
  EXPECT_EQ(c.Word("w"), "word");
  EXPECT_EQ(c.position(), 6u);
  c.ExpectEnd();
}

TEST_F(FieldCursorTest, ErrorsNameFileLineRecordFieldAndProblem) {
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 1 2 abc");
        c.Finite("x");
        c.Finite("y");
        c.Finite("range 4");
      },
      {"log.clf:12: FLASER: field 4 (range 4): 'abc' is not a number"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER inf");
        c.Finite("x");
      },
      {"log.clf:12: FLASER:", "field 2 (x)", "not a finite number"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER nan");
        c.Finite("x");
      },
      {"log.clf:12:", "not a finite number"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 0");
        c.Positive("size");
      },
      {"log.clf:12: FLASER:", "(size)", "must be > 0"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 1.5");
        c.Integer("count");
      },
      {"log.clf:12: FLASER:", "'1.5' is not an integer"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 11");
        c.IntegerIn("count", 1, 10);
      },
      {"log.clf:12: FLASER:", "11 is outside [1, 10]"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 1");
        c.Finite("x");
        c.Finite("y");
      },
      {"log.clf:12: FLASER:", "line ends after 2 fields", "(y)", "truncated line?"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        FieldCursor c = Cursor("FLASER 1 2");
        c.Finite("x");
        c.ExpectEnd();
      },
      {"log.clf:12: FLASER:", "expected 2 fields, found 3", "extra field '2'"}));
}

// ------------------------------------------------------------------ output

TEST(FormatDoubleTest, RoundTripsExactly) {
  std::vector<double> values = {0.0,    -0.0,    0.1,         1.0 / 3.0,   81.91,
                                1e-310, DBL_MAX, -DBL_MIN,    DBL_EPSILON, 1134864629.895182,
                                M_PI,   -M_PI,   123456789.0, 1e22,        5e-324};
  std::mt19937_64 rng(42);
  for (int i = 0; i < 20000; ++i) {
    const uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof(v));
    if (std::isfinite(v)) values.push_back(v);
  }
  std::uniform_real_distribution<double> human(-1000.0, 1000.0);
  for (int i = 0; i < 2000; ++i) values.push_back(human(rng));
  for (double v : values) {
    const std::string text = FormatDouble(v);
    double back = 0.0;
    ASSERT_TRUE(ParseDouble(text, &back)) << text;
    ASSERT_EQ(std::memcmp(&back, &v, sizeof(v)), 0) << text;  // bit-exact, sign of zero too
  }
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(2.0), "2");
}

TEST(FormatFixedTest, RoundsToDecimals) {
  EXPECT_EQ(FormatFixed(81.91, 3), "81.910");
  EXPECT_EQ(FormatFixed(1.23456, 3), "1.235");
  EXPECT_EQ(FormatFixed(0.0, 3), "0.000");
}

TEST(TextWriterTest, CommitWritesFileAndRemovesTemporary) {
  const std::string path = ScratchDir() + "/out.txt";
  {
    TextWriter w(path);
    w.WriteLine("hello");
    w.Write("world");
    w.Commit();
  }
  EXPECT_EQ(Slurp(path), "hello\nworld");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(TextWriterTest, NoFileLeftWhenNotCommitted) {
  const std::string path = ScratchDir() + "/never.txt";
  {
    TextWriter w(path);
    w.WriteLine("half a file");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(TextWriterTest, UncommittedWriteKeepsThePreviousFile) {
  const std::string path = WriteScratchFile("keep.txt", "good old content\n");
  try {
    TextWriter w(path);
    w.WriteLine("new content that fails half way");
    throw std::runtime_error("simulated failure");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(Slurp(path), "good old content\n");
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(TextWriterTest, GzipOutputReadsBack) {
  const std::string path = ScratchDir() + "/out.txt.gz";
  {
    TextWriter w(path);
    for (int i = 0; i < 1000; ++i) w.WriteLine("row " + std::to_string(i));
    w.Commit();
  }
  const std::string raw = Slurp(path);
  ASSERT_GE(raw.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(raw[0]), 0x1f);  // gzip magic
  EXPECT_EQ(static_cast<unsigned char>(raw[1]), 0x8b);
  const std::vector<std::string> lines = ReadAllLines(path);
  ASSERT_EQ(lines.size(), 1000u);
  EXPECT_EQ(lines[999], "row 999");
}

TEST(TextWriterTest, UnwritableDirectoryThrows) {
  const std::string path = ScratchDir() + "/no/such/dir/out.txt";
  EXPECT_TRUE(ThrowsInputError([&] { TextWriter w(path); }, {path, "cannot write"}));
}

TEST(PathHelpersTest, EnsureDirectoryAndResolveRelativeTo) {
  const std::string dir = ScratchDir() + "/a/b/c";
  EnsureDirectory(dir);
  EXPECT_TRUE(std::filesystem::is_directory(dir));
  EXPECT_EQ(ResolveRelativeTo("/data/logs/run.clf", "images/0001.png"),
            "/data/logs/images/0001.png");
  EXPECT_EQ(ResolveRelativeTo("/data/logs/run.clf", "../maps/m.yaml"), "/data/maps/m.yaml");
  EXPECT_EQ(ResolveRelativeTo("/data/logs/run.clf", "/abs/x.png"), "/abs/x.png");
}

}  // namespace
}  // namespace sightline::io
